// A window of counts (cycles, packets, frames) in which something happens: the one way the
// simulators and the mock say when an injected fault is on. Header only; real-time safe.
#pragma once

#include <cstdint>

namespace sketchbot {

struct Window {
  std::int64_t from = -1;  ///< first count inside; < 0: never
  std::int64_t count = 0;  ///< how many from there; 0: every one from there on

  [[nodiscard]] constexpr bool contains(std::int64_t i) const noexcept {
    return from >= 0 && i >= from && (count == 0 || i - from < count);
  }
};

}  // namespace sketchbot
