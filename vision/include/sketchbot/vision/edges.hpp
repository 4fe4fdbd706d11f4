// Edges: Gaussian blur, then Canny (the paper's first step), with thresholds given or chosen
// from the image.
//
// Automatic thresholds (docs/sketch-plan.md): the Sobel gradient magnitude (L2, 3×3, the one
// Canny itself uses) of the blurred image; high = the `auto_percentile` quantile of the
// magnitudes of all pixels (MATLAB's rule: by default 90 % of pixels are not edges), never below
// `auto_min_high` (so a flat synthetic image does not turn its noise into edges); low =
// `auto_low_ratio` · high.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

struct EdgeOptions {
  double blur_sigma_px = 1.4;  ///< Gaussian blur; 0 = none
  double low = 0;              ///< Canny hysteresis thresholds; both 0 = automatic
  double high = 0;
  double auto_percentile = 0.90;
  double auto_low_ratio = 0.4;
  double auto_min_high = 40;
};

struct Edges {
  cv::Mat mask;              ///< CV_8UC1, 255 on edge pixels
  double low = 0, high = 0;  ///< the thresholds used
  int pixels = 0;            ///< edge pixels
};

/// Checks the options; returns a one-line reason or "".
Result<> check(const EdgeOptions& o);

/// Blur + Canny on an 8-bit grayscale image.
Edges detect_edges(const cv::Mat& gray, const EdgeOptions& o);

}  // namespace sketchbot::vision
