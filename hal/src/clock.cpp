#include "sketchbot/hal/clock.hpp"

#include <cerrno>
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

void MonotonicClock::sleep_until_ns(std::int64_t deadline_ns) noexcept {
  if (deadline_ns < 0) return;
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000),
                    static_cast<long>(deadline_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace sketchbot::hal
