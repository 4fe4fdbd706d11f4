// A per-joint PID (after control_toolbox's Pid, ARCHITECTURE.md).
//
//   u = kp·e + I + kd·ė_f + ff,   e = r − y,   ė = ṙ − ẏ (the measured velocity: no kick on
//   set-point steps), ė_f low-passed at derivative_cutoff_hz (0: unfiltered)
//   I += ki·e·dt (the integral stores the gain-weighted term, so retuning ki causes no bump),
//   clamped to ±integral_limit; anti-windup by conditional integration: while the output is
//   saturated, the integral only moves back towards zero.
//   u is clamped to ±output_limit. dt ≤ 0 returns the last output unchanged.
// reset() starts bumplessly: integral 0, derivative filter seeded with the first error rate.
// Real-time safe: no allocation, no exceptions, no branches on anything but numbers.
#pragma once

#include "sketchbot/config/robot_config.hpp"

namespace sketchbot::rt {

class Pid {
 public:
  Pid() = default;
  explicit Pid(const config::PidGains& g) noexcept : g_(g) {}

  void reset() noexcept {
    integral_ = 0;
    d_filtered_ = 0;
    started_ = false;
    output_ = 0;
  }
  /// e = reference − measured, e_dot = reference rate − measured rate, ff added before the clamp.
  double update(double e, double e_dot, double dt, double ff = 0) noexcept;

  [[nodiscard]] double integral() const noexcept { return integral_; }
  [[nodiscard]] double output() const noexcept { return output_; }
  [[nodiscard]] bool saturated() const noexcept { return saturated_; }
  [[nodiscard]] const config::PidGains& gains() const noexcept { return g_; }

 private:
  config::PidGains g_;
  double integral_ = 0;
  double d_filtered_ = 0;
  double output_ = 0;
  bool started_ = false;
  bool saturated_ = false;
};

}  // namespace sketchbot::rt
