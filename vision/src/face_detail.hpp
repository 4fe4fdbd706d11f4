// What the features traced on the picture share (glasses.cpp, hair.cpp).
#pragma once

#include <algorithm>
#include <opencv2/core.hpp>

namespace sketchbot::vision::detail {

/// A face's own contrast: the 90th less the 10th percentile of `smooth` (CV_32FC1) over `box`,
/// at least `least` grey levels; 0 where the box is outside the picture.
inline double face_contrast(const cv::Mat& smooth, const cv::Rect& box, double least = 20) {
  const cv::Rect in = box & cv::Rect(0, 0, smooth.cols, smooth.rows);
  if (in.area() == 0) return 0;
  cv::Mat values = smooth(in).clone().reshape(1, 1);
  cv::sort(values, values, cv::SORT_ASCENDING);
  const auto at = [&](double q) {
    return static_cast<double>(values.at<float>(0, static_cast<int>(q * (values.cols - 1))));
  };
  return std::max(least, at(0.9) - at(0.1));
}

}  // namespace sketchbot::vision::detail
