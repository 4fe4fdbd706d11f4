// How the drawing will look, and how close its tone is to the picture's: the plan rendered
// with the pen's width at the drawing's real size, both blurred as an eye at reading distance
// blurs them, and compared. docs/sketch-plan.md, "The tone self-check".
//
// The measure: the picture (grey / 255) and the drawing (1 − the pen's cover) on a grid of
// `grid_m` on the paper over the picture's box, both blurred by a Gaussian of σ = blur_m;
// then SSIM (Wang, Bovik, Sheikh, Simoncelli 2004: an 11 × 11 Gaussian window of σ 1.5 cells,
// C1 = 0.01², C2 = 0.03², the mean of its map) and Pearson's correlation of the two.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sketchbot/kinematics/image_map.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

struct ViewOptions {
  double pen_width_m = 0.0005;
  double blur_m = 0.001;        ///< --view-blur-mm
  double grid_m = 0.0005;       ///< the comparison grid's cell on the paper
  double render_px_per_mm = 8;  ///< the pen is rendered at this resolution, then averaged
};

struct ToneScore {
  double ssim = 0, corr = 0;
  double picture_dark = 0, drawing_dark = 0;  ///< mean darkness, 0..1
};

struct ToneCheck {
  ToneScore whole;
  std::vector<ToneScore> boxes;  ///< one per box given (the faces)
};

/// The pen's cover (0..1, CV_32FC1) of `strokes` (table metres, drawn through `map` from an
/// image of `image` pixels) over the picture's box on the paper, at `px_per_mm`.
cv::Mat render_cover(const Polylines& strokes, const kinematics::ImageToTable& map, cv::Size image,
                     double pen_width_m, double px_per_mm);

/// The self-check: the picture against the drawing, whole and inside each box (image pixels).
ToneCheck tone_check(const cv::Mat& gray, const Polylines& strokes,
                     const kinematics::ImageToTable& map, const std::vector<cv::Rect>& boxes,
                     const ViewOptions& o = {});

/// SSIM and correlation of two single-channel float images of one size (0..1), inside `roi`.
ToneScore compare_tones(const cv::Mat& picture, const cv::Mat& drawing, const cv::Rect& roi);

/// The preview: the picture and the drawing as the pen will draw it, side by side at the
/// drawing's real size (`px_per_mm`), as a PNG; empty on failure.
std::string preview_png(const cv::Mat& gray, const Polylines& strokes,
                        const kinematics::ImageToTable& map, double pen_width_m,
                        double px_per_mm = 6);

}  // namespace sketchbot::vision
