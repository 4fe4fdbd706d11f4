// One cycle of the controller and its safety supervisor, between the backend's read and write.
//
// Phases: approach (a joint-space move from where the arm stands to the path's start, at a
// fraction of each joint's speed limit) → draw (the timed path: table → robot → IK, central
// differences for the reference rates) → return (joint space, back where it started) → done.
// Each cycle the supervisor checks, in this order: the backend's status (fault), feedback
// (degraded for safety.feedback_timeout_cycles in a row), NaN/inf in the measurement, joint
// limits (± safety.limit_margin_rad), the tracking error (safety.tracking_error_rad), the
// loop's overrun escalation, and a stop request (SIGINT/SIGTERM). A fault the loop can still
// act on (limits, tracking, overrun, stop request, IK failure) starts the controlled stop:
// pen up over safety.stop_lift_s (if it is down), hold safety.stop_hold_s, then finish; one it
// cannot (backend, feedback, NaN) finishes at once. When step() returns false the caller
// deactivates the backend (stiffness off): that is the safe state every stop ends in.
// Per joint a PID (pid.hpp) closes the loop: effort backends get the reference, its rate and
// the configured impedance gains plus the PID's effort; position backends the reference plus
// the PID's correction. step() is real-time safe: no allocation, no exceptions, no I/O.
#pragma once

#include <array>
#include <cstdint>
#include <string>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/rt/pid.hpp"
#include "sketchbot/rt/timed_path.hpp"

namespace sketchbot::rt {

enum class Phase : std::uint8_t { approach, draw, ret, stop_lift, stop_hold, finished };
const char* to_string(Phase p) noexcept;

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
};
const char* to_string(StopReason r) noexcept;
/// The process exit code for a stop: 0 done, 3 signal, 4.. faults (docs/sketchd.md).
int exit_code(StopReason r) noexcept;

/// One log sample (the loop fills it, a non-real-time thread writes it).
struct LogRecord {
  double t_s = 0;
  std::int32_t stroke = -1;
  std::uint8_t pen_down = 0;
  Phase phase = Phase::approach;
  hal::Status status = hal::Status::ok;
  std::array<double, hal::kMaxJoints> q_ref{};
  std::array<double, hal::kMaxJoints> q{};
  std::array<double, hal::kMaxJoints> effort{};
  std::array<double, 3> p_ref_m{};   ///< reference pen position, table frame
  std::array<double, 3> p_meas_m{};  ///< FK of the measured joints, table frame
};

class Controller {
 public:
  Controller(const config::RobotConfig& cfg, const PathGeometry& g, const TimedPath& path,
             hal::CommandInterface interface);

  /// Start-up, after the backend's first read: plans the approach and the return from the
  /// measured state. Fails (with the reason) when the state is not usable.
  hal::StepResult start(const hal::JointState& s);

  /// One cycle at controller time t_s (0 at start, dt_s after each cycle). Fills `cmd` and
  /// `rec`. Returns false once finished (the caller deactivates the backend). The first call
  /// starts the approach from the state it is given (bumpless: the arm may have moved since
  /// start(), e.g. sagged while its actuators were limp).
  bool step(double t_s, double dt_s, const hal::JointState& s, hal::Status status,
            bool stop_requested, bool overrun_fault, hal::JointCommand& cmd,
            LogRecord& rec) noexcept;

  [[nodiscard]] Phase phase() const noexcept { return phase_; }
  [[nodiscard]] StopReason reason() const noexcept { return reason_; }
  /// The joint a limit or tracking fault concerns (config order), or -1.
  [[nodiscard]] int fault_joint() const noexcept { return fault_joint_; }
  /// What happened, for the exit message (not real-time safe).
  [[nodiscard]] std::string describe() const;
  [[nodiscard]] double total_time_s() const noexcept { return t_return_end_; }
  [[nodiscard]] std::size_t joint_count() const noexcept { return n_; }

 private:
  void begin_stop(StopReason r, int joint, double t) noexcept;
  bool finish(StopReason r, int joint, hal::JointCommand& cmd) noexcept;
  // Joint-space move q0 → q1 over T: cosine profile.
  void joint_move(const std::array<double, hal::kMaxJoints>& q0,
                  const std::array<double, hal::kMaxJoints>& q1, double T, double tau,
                  std::array<double, hal::kMaxJoints>& q,
                  std::array<double, hal::kMaxJoints>& qd) const noexcept;
  double move_time(const std::array<double, hal::kMaxJoints>& q0,
                   const std::array<double, hal::kMaxJoints>& q1) const;
  // Driven → all joints (held ones at their angles).
  void expand(const kinematics::DrivenJoints& d,
              std::array<double, hal::kMaxJoints>& q) const noexcept;
  Eigen::Vector3d table_of(const std::array<double, hal::kMaxJoints>& q) const noexcept;

  const config::RobotConfig& cfg_;
  const PathGeometry& g_;
  const TimedPath& path_;
  hal::CommandInterface interface_;
  std::size_t n_ = 0;
  std::array<int, 3> driven_{};  ///< config index of each driven joint
  std::array<double, hal::kMaxJoints> hold_{};
  std::array<bool, hal::kMaxJoints> held_{};
  std::array<Pid, hal::kMaxJoints> pid_{};
  Eigen::Matrix3d a_inv_ = Eigen::Matrix3d::Identity();  ///< robot → table
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();

  std::array<double, hal::kMaxJoints> q_home_{};   ///< where it started
  std::array<double, hal::kMaxJoints> q_start_{};  ///< the path's first point
  std::array<double, hal::kMaxJoints> q_end_{};    ///< the path's last point
  double t_approach_end_ = 0, t_draw_end_ = 0, t_return_end_ = 0;

  Phase phase_ = Phase::approach;
  StopReason reason_ = StopReason::none;
  int fault_joint_ = -1;
  int degraded_run_ = 0;
  kinematics::DrivenJoints seed_ = kinematics::DrivenJoints::Zero();
  std::array<double, hal::kMaxJoints> ref_{}, ref_rate_{};
  Eigen::Vector3d ref_table_ = Eigen::Vector3d::Zero();
  bool ref_pen_down_ = false;
  double stop_t0_ = 0;
  Eigen::Vector3d stop_from_ = Eigen::Vector3d::Zero();
  bool stop_lifts_ = false;
  bool anchored_ = false;  ///< the first step re-anchors the approach at what it measures
};

}  // namespace sketchbot::rt
