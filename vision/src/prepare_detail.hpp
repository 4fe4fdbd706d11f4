// What prepare.cpp's steps share (vision/src only).
#pragma once

#include <opencv2/core.hpp>

#include "sketchbot/vision/prepare.hpp"

namespace sketchbot::vision {

/// Automatic mode's choice, and the faces of a photo (prepare_mode.cpp): ink for line art (bold
/// line art filled), portrait for a photo with a face, tone for a photo without one, else
/// centerline. Sets out.mode, its reason, the ink and the faces; fails only when portrait mode
/// cannot search for faces.
Result<> choose_mode(const cv::Mat& gray, const PrepareOptions& o, Prepared& out);

}  // namespace sketchbot::vision
