// Time sources for the loop and the backends, in nanoseconds on one monotonic time line.
//
// MonotonicClock reads CLOCK_MONOTONIC (real runs). VirtualClock is advanced by its owner
// (the loop in lock-step simulation), so simulations run as fast as they compute. Both are
// real-time safe: now_ns() is one vDSO call or one load.
#pragma once

#include <cstdint>

namespace sketchbot::hal {

/// CLOCK_MONOTONIC in nanoseconds (one vDSO call).
std::int64_t monotonic_ns() noexcept;

class Clock {
 public:
  virtual ~Clock() = default;
  [[nodiscard]] virtual std::int64_t now_ns() const noexcept = 0;
};

class MonotonicClock final : public Clock {
 public:
  [[nodiscard]] std::int64_t now_ns() const noexcept override;
};

class VirtualClock final : public Clock {
 public:
  explicit VirtualClock(std::int64_t start_ns = 0) noexcept : now_(start_ns) {}
  [[nodiscard]] std::int64_t now_ns() const noexcept override { return now_; }
  void set_ns(std::int64_t t) noexcept { now_ = t; }
  void advance_ns(std::int64_t dt) noexcept { now_ += dt; }

 private:
  std::int64_t now_;
};

}  // namespace sketchbot::hal
