// Image decoders: PNG through libpng, JPEG through libjpeg-turbo, PNM (P1–P6) and BMP (1, 4, 8,
// 16, 24 and 32 bits, uncompressed or bit fields) here. Each returns the image as OpenCV's
// imdecode(IMREAD_UNCHANGED) would: 8 or 16 bits per channel; 1 channel for grey, 3 for colour
// (BGR), 4 with alpha (BGRA, grey with alpha expanded to BGRA), so what follows is the same.
// Errors are one line, without the file name. Host only; used by image_io.cpp.
#pragma once

#include <cstdint>
#include <opencv2/core.hpp>
#include <span>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision::codecs {

Result<cv::Mat> decode_png(std::span<const unsigned char> bytes);
Result<cv::Mat> decode_jpeg(std::span<const unsigned char> bytes);
Result<cv::Mat> decode_pnm(std::span<const unsigned char> bytes);
Result<cv::Mat> decode_bmp(std::span<const unsigned char> bytes);

/// A PNM header's number from b[i] on: whitespace and comments (# to the end of the line, CR or
/// LF) skipped, then at most 9 decimal digits, at most `max`; i moves past it. The loader's
/// sniffer and the decoder both read the header with it, so they cannot read it apart.
bool pnm_number(std::span<const unsigned char> b, std::size_t& i, std::int64_t& out,
                std::int64_t max);

/// A PNG of an 8-bit BGR image (for sketch-render's overlay); empty on failure.
std::string encode_png(const cv::Mat& bgr);

}  // namespace sketchbot::vision::codecs
