// Loading the picture to draw (host only): PNG through libpng, JPEG through libjpeg-turbo, PNM
// and BMP by our own readers (vision/src/codecs.hpp); OpenCV only for what follows.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <span>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

struct LoadedImage {
  cv::Mat gray;    ///< 8-bit single channel, scaled as asked
  cv::Mat source;  ///< the same before scaling: the source's own pixels, in grey
  int source_width = 0;
  int source_height = 0;
  int source_channels = 0;
};

/// What an image file's header declares, read before any decoding.
struct ImageHeader {
  std::string format;  ///< "PNG", "JPEG", "BMP", "PNM"
  std::int64_t width = 0, height = 0;
};
/// The format and size from the first bytes of PNG, JPEG (its first frame header), BMP and
/// PGM/PPM/PBM files; nullopt for anything else or a header cut short.
std::optional<ImageHeader> read_image_header(std::span<const unsigned char> bytes);

/// What load_grayscale decodes at most: larger headers are refused before decoding.
inline constexpr std::int64_t kMaxImageSidePx = 30000;
inline constexpr std::int64_t kMaxImagePixels = 50'000'000;

/// Reads PNG, JPEG, PNM (P1–P6) and BMP and converts it to 8-bit grayscale;
/// an alpha channel is composited onto white (transparent = paper). With max_side_px > 0 the
/// image is scaled (area interpolation, aspect kept) so its longer side is max_side_px.
/// Errors (one line naming the file): missing or unreadable file, a format other than those,
/// a header declaring more than kMaxImageSidePx or kMaxImagePixels (refused before decoding),
/// undecodable data (the decoder's reason), a decoded size other than the header's; every
/// OpenCV exception (and allocation failure) becomes such an error.
Result<LoadedImage> load_grayscale(const std::string& path, int max_side_px = 0);

/// The same from the file's bytes (`path` names it in the messages).
Result<LoadedImage> decode_grayscale(std::span<const unsigned char> bytes, const std::string& path,
                                     int max_side_px = 0);

}  // namespace sketchbot::vision
