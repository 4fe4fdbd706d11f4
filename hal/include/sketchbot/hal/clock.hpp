// Time sources for the loop and the backends, in nanoseconds on one monotonic time line.
//
// MonotonicClock reads CLOCK_MONOTONIC (real runs) and sleeps to absolute deadlines.
// VirtualClock only moves when told to: the loop advances it in lock-step simulation (and a
// simulated hardware tick may), so simulations run as fast as they compute. Reading either is
// real-time safe: one vDSO call or one load. Backends are handed the loop's clock and read
// time from it alone.
#pragma once

#include <cstdint>

namespace sketchbot::hal {

/// CLOCK_MONOTONIC in nanoseconds (one vDSO call). For the loop's own compute-time figures and
/// for MonotonicClock; backends use the clock they are given.
std::int64_t monotonic_ns() noexcept;

class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
  /// Returns at or after `deadline_ns` (absolute). Real clock: clock_nanosleep(TIMER_ABSTIME),
  /// EINTR retried. Virtual clock: moves there at once (never backwards).
  virtual void sleep_until_ns(std::int64_t deadline_ns) noexcept = 0;
  /// True for a clock that only moves when told to (lock-step simulation).
  [[nodiscard]] virtual bool is_virtual() const noexcept = 0;
};

class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override;
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override;
  [[nodiscard]] bool is_virtual() const noexcept override { return false; }
};

class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void sleep_until_ns(std::int64_t deadline_ns) noexcept override {
    if (deadline_ns > now_) now_ = deadline_ns;
  }
  [[nodiscard]] bool is_virtual() const noexcept override { return true; }
  void set_ns(std::int64_t t) noexcept { now_ = t; }
  void advance_ns(std::int64_t dt) noexcept { now_ += dt; }

 private:
  std::int64_t now_;
};

}  // namespace sketchbot::hal
