#include "sketchbot/hal/clock.hpp"

#include <ctime>

namespace sketchbot::hal {

std::int64_t monotonic_ns() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * 1'000'000'000 + ts.tv_nsec;
}

std::int64_t MonotonicClock::now_ns() const noexcept {
  return monotonic_ns();
}

}  // namespace sketchbot::hal
