// What the simulated drive's source files share (hal/canopen/sim/src only): value conversions.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>

#include "sketchbot/hal/canopen/sim/drive_sim.hpp"

namespace sketchbot::hal::canopen::sim::detail {

inline std::int32_t as_i32(std::uint32_t v) noexcept {
  return static_cast<std::int32_t>(v);
}
inline std::int16_t as_i16(std::uint32_t v) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(v));
}
inline std::int8_t as_i8(std::uint32_t v) noexcept {
  return static_cast<std::int8_t>(static_cast<std::uint8_t>(v));
}
inline std::uint32_t raw(std::int64_t v, std::size_t bytes) noexcept {
  const std::uint64_t u = static_cast<std::uint64_t>(v);
  return bytes >= 4 ? static_cast<std::uint32_t>(u)
                    : static_cast<std::uint32_t>(u & ((1ull << (8 * bytes)) - 1));
}
inline std::int64_t saturate_i32(double x) noexcept {
  if (!(x == x)) return 0;
  if (x > 2147483647.0) return 2147483647;
  if (x < -2147483648.0) return -2147483647 - 1;
  return static_cast<std::int64_t>(std::llround(x));
}

}  // namespace sketchbot::hal::canopen::sim::detail

namespace sketchbot::hal::canopen::sim {

using can::Frame;
using detail::as_i16;
using detail::as_i32;
using detail::as_i8;
using detail::raw;
using detail::saturate_i32;

}  // namespace sketchbot::hal::canopen::sim
