// The safety supervisor: the checks one cycle's measurement must pass, in this order, and the
// stop each failure calls for (docs/sketchd.md):
//   feedback, which the controller cannot act through, so it finishes at once:
//     the backend's status (fault); degraded for feedback_timeout_cycles in a row, or the
//     oldest part of the measurement older than max_feedback_age_ns; NaN/inf in it
//   motion, which starts the controlled stop:
//     a joint beyond its limits by more than limit_margin_rad; |reference − measured| above
//     tracking_error_rad
// The overrun escalation, stop requests and IK failures are the controller's own (it sees them
// first). Real-time safe: no allocation, no exceptions, fixed-size state.
#pragma once

#include <array>
#include <cstdint>

#include "sketchbot/hal/backend.hpp"

namespace sketchbot::rt {

enum class StopReason : std::uint8_t {
  none,
  done,              ///< the plan was drawn and the arm returned
  signal,            ///< SIGINT/SIGTERM: controlled stop
  backend_fault,     ///< the backend said fault
  feedback_timeout,  ///< degraded feedback for too many cycles
  non_finite,        ///< NaN/inf in a measurement or a command
  joint_limit,       ///< a measured joint beyond its limit and margin
  tracking_error,    ///< |reference − measured| above the bound
  overrun,           ///< the loop's overrun escalation tripped
  ik_failure,        ///< a reference the IK could not solve (preflight should prevent it)
  cycle_limit,       ///< --cycles reached before the end
  no_contact,        ///< a touch-off found no paper within its travel
  button,            ///< the robot's button held (a long press): controlled stop
};
const char* to_string(StopReason r) noexcept;
/// The process exit code for a stop: 0 done, 3 signal, 4.. faults (docs/sketchd.md).
int exit_code(StopReason r) noexcept;

/// The supervisor's bounds, from the set-up's safety block and joint limits.
struct SupervisorLimits {
  std::size_t joints = 0;
  std::array<double, hal::kMaxJoints> min_rad{}, max_rad{};
  double limit_margin_rad = 0.02;
  double tracking_error_rad = 0.15;
  int feedback_timeout_cycles = 3;
  /// The oldest measurement may be this old before it is a feedback timeout:
  /// (feedback_timeout_cycles + 1) loop periods.
  std::int64_t max_feedback_age_ns = 40'000'000;
};

/// A failed check: why, and the joint it concerns (config order; -1: none in particular).
struct Finding {
  StopReason reason = StopReason::none;
  int joint = -1;
  [[nodiscard]] bool failed() const noexcept { return reason != StopReason::none; }
};

class Supervisor {
 public:
  explicit Supervisor(const SupervisorLimits& limits) noexcept : l_(limits) {}

  /// Forgets the history (the degraded run, the stale age): a new run starts.
  void reset() noexcept;
  /// The feedback checks. `now_ns` is the cycle's time on the loop's clock, against which the
  /// state's stamp is aged (0: not checked).
  Finding check_feedback(const hal::JointState& s, hal::Status status,
                         std::int64_t now_ns) noexcept;
  /// The motion checks against the reference the loop commanded: the first joint that fails.
  [[nodiscard]] Finding check_motion(const hal::JointState& s,
                                     const std::array<double, hal::kMaxJoints>& ref) const noexcept;

  /// The age that made a feedback timeout, or -1.
  [[nodiscard]] std::int64_t stale_age_ns() const noexcept { return stale_age_ns_; }
  [[nodiscard]] const SupervisorLimits& limits() const noexcept { return l_; }

 private:
  SupervisorLimits l_;
  int degraded_run_ = 0;
  std::int64_t stale_age_ns_ = -1;
};

}  // namespace sketchbot::rt
