// libFuzzer target: the SVG reader (libxml2, then our path data, transform, length and shape
// parsing and the curve flattening). Nothing may escape as an exception or a crash, and what
// it returns is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <span>

#include "sketchbot/vision/svg_input.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sketchbot::vision::SvgOptions o;
  // A tolerance of 1/200 of the page, as fitting it onto a 150 mm region at 0.75 mm would.
  o.tolerance = [](const sketchbot::vision::SvgPage& p) { return std::max(p.w, p.h) / 200; };
  const auto d = sketchbot::vision::read_svg(std::span(reinterpret_cast<const char*>(data), size),
                                             "fuzz.svg", o);
  if (d)
    for (const auto& l : d->lines)
      for (const auto& q : l.points)
        if (!std::isfinite(q.x) || !std::isfinite(q.y)) __builtin_trap();
  return 0;
}
