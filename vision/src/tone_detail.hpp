// What the tone hatching's source files share (vision/src only): the flow field the
// streamlines follow, the streamlines themselves and their zig-zag links (streamlines.cpp), and
// the faces' soft masks.
#pragma once

#include <cmath>
#include <opencv2/core.hpp>
#include <vector>

#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision::detail {

// The flow, as the doubled angle's unit vector (so that it interpolates across ±90°).
struct Field {
  cv::Mat c2, s2;  // cos 2θ, sin 2θ
  explicit Field(const cv::Mat& angle) {
    c2.create(angle.size(), CV_32FC1);
    s2.create(angle.size(), CV_32FC1);
    for (int y = 0; y < angle.rows; ++y)
      for (int x = 0; x < angle.cols; ++x) {
        const float a = angle.at<float>(y, x);
        c2.at<float>(y, x) = std::cos(2 * a);
        s2.at<float>(y, x) = std::sin(2 * a);
      }
  }
  [[nodiscard]] static double bilinear(const cv::Mat& m, double x, double y) {
    // Pixel centres at integer + 0.5.
    const double u = std::clamp(x - 0.5, 0.0, m.cols - 1.0);
    const double v = std::clamp(y - 0.5, 0.0, m.rows - 1.0);
    const int x0 = std::min(static_cast<int>(u), m.cols - 2 < 0 ? 0 : m.cols - 2);
    const int y0 = std::min(static_cast<int>(v), m.rows - 2 < 0 ? 0 : m.rows - 2);
    const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
    const double fx = u - x0, fy = v - y0;
    return (1 - fy) * ((1 - fx) * m.at<float>(y0, x0) + fx * m.at<float>(y0, x1)) +
           fy * ((1 - fx) * m.at<float>(y1, x0) + fx * m.at<float>(y1, x1));
  }
  // The unit direction at (x, y), turned by `turn` (radians), its sign free.
  [[nodiscard]] cv::Point2d dir(double x, double y, double turn) const {
    const double c = bilinear(c2, x, y), s = bilinear(s2, x, y);
    const double a = 0.5 * std::atan2(s, c) + turn;
    return {std::cos(a), std::sin(a)};
  }
};

// A box's soft mask (1 inside, falling off over a tenth of its size), for face weights.
cv::Mat face_weight(cv::Size size, const std::vector<cv::Rect>& faces);

// Evenly spaced streamlines of `field` turned by `turn` inside `mask`: `sep` is the separation
// at each pixel (CV_32FC1, pixels), at least min_sep (Jobard–Lefer seeding).
std::vector<std::vector<cv::Point2d>> streamlines(const Field& field, double turn,
                                                  const cv::Mat& mask, const cv::Mat& sep,
                                                  double min_sep);

// Links neighbouring line ends into zig-zags: the shortest links first, each end once, no
// cycle, the link inside `mask` and clear of every other line.
int link_zigzag(std::vector<std::vector<cv::Point2d>>& lines, const cv::Mat& mask, double sep,
                Polylines& out);

}  // namespace sketchbot::vision::detail
