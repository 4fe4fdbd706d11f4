// libFuzzer target: the image loader (header sniffing, the size bound, OpenCV's decoders and
// every conversion after them). Nothing may escape as an exception or a crash.
#include <cstddef>
#include <cstdint>
#include <span>

#include "sketchbot/vision/image_io.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const auto img = sketchbot::vision::decode_grayscale(std::span(data, size), "fuzz.img", 64);
  if (img && (img->gray.empty() || img->gray.type() != CV_8UC1)) __builtin_trap();
  return 0;
}
