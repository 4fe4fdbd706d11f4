#include "sketchbot/rt/supervisor.hpp"

#include <bit>
#include <cmath>

namespace sketchbot::rt {

const char* to_string(StopReason r) noexcept {
  switch (r) {
    case StopReason::none:
      return "running";
    case StopReason::done:
      return "done";
    case StopReason::signal:
      return "stopped by a signal";
    case StopReason::button:
      return "stopped by the robot's button (a long press)";
    case StopReason::backend_fault:
      return "backend fault";
    case StopReason::feedback_timeout:
      return "feedback timeout";
    case StopReason::non_finite:
      return "non-finite value";
    case StopReason::joint_limit:
      return "joint limit";
    case StopReason::tracking_error:
      return "tracking error";
    case StopReason::overrun:
      return "loop overruns";
    case StopReason::ik_failure:
      return "IK failure";
    case StopReason::cycle_limit:
      return "cycle limit reached";
    case StopReason::no_contact:
      return "no contact";
  }
  return "?";
}

int exit_code(StopReason r) noexcept {
  switch (r) {
    case StopReason::none:
    case StopReason::done:
    case StopReason::cycle_limit:
      return 0;
    case StopReason::signal:
    case StopReason::button:
      return 3;
    case StopReason::backend_fault:
      return 4;
    case StopReason::feedback_timeout:
      return 5;
    case StopReason::non_finite:
      return 6;
    case StopReason::joint_limit:
      return 7;
    case StopReason::tracking_error:
      return 8;
    case StopReason::overrun:
      return 9;
    case StopReason::ik_failure:
      return 10;
    case StopReason::no_contact:
      return 12;
  }
  return 1;
}

void Supervisor::reset() noexcept {
  degraded_run_ = 0;
  stale_age_ns_ = -1;
}

Finding Supervisor::check_feedback(const hal::JointState& s, hal::Status status,
                                   std::int64_t now_ns) noexcept {
  if (status == hal::Status::fault) return {StopReason::backend_fault, -1};
  degraded_run_ = status == hal::Status::degraded ? degraded_run_ + 1 : 0;
  // The joint to name: the first one the backend marks stale.
  const int stale = s.stale_joints == 0 ? -1 : std::countr_zero(s.stale_joints);
  if (degraded_run_ >= l_.feedback_timeout_cycles) return {StopReason::feedback_timeout, stale};
  // The oldest part of the measurement, aged on the loop's clock: a backend that goes on
  // saying ok with old data is a feedback timeout too.
  if (now_ns > 0 && s.stamp_ns != 0) {
    const std::int64_t age = now_ns - static_cast<std::int64_t>(s.stamp_ns);
    if (age > l_.max_feedback_age_ns) {
      stale_age_ns_ = age;
      return {StopReason::feedback_timeout, stale};
    }
  }
  for (std::size_t i = 0; i < l_.joints; ++i) {
    if (!std::isfinite(s.position_rad[i]) || !std::isfinite(s.velocity_rad_s[i])) {
      return {StopReason::non_finite, static_cast<int>(i)};
    }
  }
  return {};
}

Finding Supervisor::check_motion(const hal::JointState& s,
                                 const std::array<double, hal::kMaxJoints>& ref) const noexcept {
  const double m = l_.limit_margin_rad;
  for (std::size_t i = 0; i < l_.joints; ++i) {
    const double q = s.position_rad[i];
    if (q < l_.min_rad[i] - m || q > l_.max_rad[i] + m) {
      return {StopReason::joint_limit, static_cast<int>(i)};
    }
    if (std::abs(ref[i] - q) > l_.tracking_error_rad) {
      return {StopReason::tracking_error, static_cast<int>(i)};
    }
  }
  return {};
}

}  // namespace sketchbot::rt
