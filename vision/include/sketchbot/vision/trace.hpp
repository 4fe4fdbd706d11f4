// Edge pixels → polylines, in image coordinates (pixels; a pixel's centre is at its column and
// row + 0.5, so the image covers [0, width] × [0, height]).
//
// Two ways:
//   border      the paper's method: Suzuki–Abe border following (OpenCV findContours, every
//               contour as a closed polyline, in the order found). Around a one-pixel-wide edge
//               the border runs out and back, so every edge is drawn about twice.
//   centerline  each edge chain once: the mask is thinned to a one-pixel, 8-connected skeleton
//               without corner pixels; pixels with two neighbours are chain pixels, the others
//               (ends, junctions) are nodes; a walk from every node along every unvisited chain
//               gives open polylines between nodes, adjacent nodes are linked once (a spanning
//               forest of each junction cluster), and what is left are loops, which become closed
//               polylines. Every skeleton pixel lies on exactly one polyline (nodes end several).
#pragma once

#include <opencv2/core.hpp>
#include <vector>

namespace sketchbot::vision {

struct Polyline {
  std::vector<cv::Point2d> points;
  bool closed = false;  ///< a loop: the last point repeats the first
  [[nodiscard]] double length() const;
};
using Polylines = std::vector<Polyline>;

/// What centerline tracing saw.
struct TraceCounts {
  int skeleton_pixels = 0;  ///< pixels after thinning
  int isolated_pixels = 0;  ///< single pixels: edge pixels no polyline can draw
  cv::Mat skeleton;         ///< CV_8UC1, 255 on the skeleton that was traced
};

/// Thins a binary mask (non-zero = set) in place: Zhang–Suen, then removal of the corner pixels
/// of 4-connected staircases, so that every remaining pixel with two neighbours lies on a chain.
/// With keep_tips, a pixel whose only two neighbours touch each other (the tip of a thick
/// diagonal line) is kept as an end: ink lines keep their length; Canny edges do not need it.
void thin_edges(cv::Mat& mask, bool keep_tips = false);

Polylines trace_border(const cv::Mat& mask);
/// With prune_px > 0, spurs are removed after thinning: chains from an end pixel that reach a
/// junction within prune_px pixels (thinning a thick line leaves them at its corners and ends).
Polylines trace_centerline(const cv::Mat& mask, TraceCounts* counts = nullptr, int prune_px = 0,
                           bool keep_tips = false);

/// Thinning bends a thick line's skeleton into a corner of its end cap. At every free end (one
/// no other polyline shares) of an open polyline at least 4 × len_px long, the first len_px of
/// the chain is replaced by a straight piece as long, in the direction of the chain's next
/// 2 × len_px.
void straighten_ends(Polylines& lines, double len_px);

/// Moves each interior point towards its neighbours' mean ((1, 2, 1) / 4), `passes` times; the
/// ends of open polylines stay, loops wrap. With two passes (the default) no point of a lattice
/// path moves as much as 0.75 px (the corner of a one-pixel spike moves most).
void smooth(Polylines& lines, int passes);

}  // namespace sketchbot::vision
