// Loading the picture to draw (host only; OpenCV imgcodecs).
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

struct LoadedImage {
  cv::Mat gray;  ///< 8-bit single channel
  int source_width = 0;
  int source_height = 0;
  int source_channels = 0;
};

/// Reads PNG, JPEG, PGM, BMP (anything imgcodecs decodes) and converts it to 8-bit grayscale;
/// an alpha channel is composited onto white (transparent = paper). With max_side_px > 0 the
/// image is scaled (area interpolation, aspect kept) so its longer side is max_side_px.
/// Errors (one line naming the file): missing or unreadable file, undecodable data, empty image.
Result<LoadedImage> load_grayscale(const std::string& path, int max_side_px = 0);

}  // namespace sketchbot::vision
