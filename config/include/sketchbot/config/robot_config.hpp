// One robot set-up, as read from its YAML file (docs/config-format.md), typed and validated.
//
// Units are SI: metres, radians, seconds. Frames: the robot (NAO torso) frame has x forward,
// y to the robot's left, z up; the table frame is whatever the calibration maps from.
// Plain data: start-up code builds it, the loop reads copies of what it needs.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/core/limits.hpp"
#include "sketchbot/kinematics/model_types.hpp"

namespace sketchbot::config {

struct ArmConfig {
  kinematics::ArmKind model = kinematics::ArmKind::reduced;
  kinematics::NaoArmGeometry geometry;
};
/// The config's word for a model kind (nao_right_arm_reduced, ...).
std::string_view to_string(kinematics::ArmKind m);

/// Per-joint PID gains. Units follow the backend's command interface: N·m/rad for effort
/// backends, rad/rad (a position correction) for position backends.
struct PidGains {
  double kp = 0;
  double ki = 0;
  double kd = 0;
  double integral_limit = 0;        ///< clamp of the integral term, in output units
  double output_limit = 0;          ///< clamp of the PID output, in output units
  double derivative_cutoff_hz = 0;  ///< low-pass on the derivative; 0 = unfiltered
};

struct JointConfig {
  std::string name;
  Mark mark;  ///< where the joint's entry starts, for later messages
  double min_rad = 0;
  double max_rad = 0;
  double max_speed_rad_s = 0;
  /// The timed path keeps the joint's acceleration under this; 0 (the default): not limited.
  double max_accel_rad_s2 = 0;
  PidGains pid;
  /// Joints the model does not drive are held at this angle.
  std::optional<double> hold_rad;
  // A backend's own keys in the joint's entry (can_id, actuator, sim, ...) are read by the
  // backend (hal/), not here.
  /// Effort backends with an impedance law (MIT): the actuator's own stiffness and damping
  /// around the reference the loop sends (joint units: N·m/rad, N·m·s/rad); the PID's effort
  /// is added as feed-forward. 0, 0: pure effort.
  double impedance_kp = 0;
  double impedance_kd = 0;
  /// Position backends (NAO): the stiffness the joint is driven with, 0..1.
  double stiffness = 1.0;
  /// The joint's model for the torque feed-forward (FeedforwardConfig): joint units, at the
  /// joint. Zeros where not known.
  struct Model {
    double inertia_kg_m2 = 0;     ///< J: τ = J·q̈
    double viscous_nm_s_rad = 0;  ///< b: τ = b·q̇
    double coulomb_nm = 0;        ///< c: τ = c·sgn(q̇)
    double gravity_nm = 0;        ///< g: the weight's torque is −g·sin(q − gravity_zero_rad)
    double gravity_zero_rad = 0;
  } model;
};

/// Feed-forward in the joint controllers (docs/config-format.md, "feedforward"): the
/// reference's own rates turned into the command, so the PID acts on what the model misses.
/// Every gain 0 (the default, and a set-up without the block): the command is as before.
struct FeedforwardConfig {
  /// The command leads the reference by this much (its velocity and acceleration carry it
  /// on): the delay between a command and its effect, as measured (sketch-calibrate identify)
  /// or one loop period (the command acts one cycle after the reading it answers).
  double lead_s = 0;
  /// Effort backends: the gain on J·q̈_ref, on b·q̇_ref + c·sgn(q̇_ref), and on the weight's
  /// torque at the reference (each joint's model). 0: off; 1: the model as it stands.
  double inertia = 0;
  double friction = 0;
  double gravity = 0;
  /// Below this joint speed the Coulomb term is blended in linearly (no chatter at rest).
  double coulomb_blend_rad_s = 0.01;
};

/// How the timed path moves the pen (table frame).
struct MotionConfig {
  double draw_speed_m_s = 0.02;    ///< pen-down cruise speed
  double draw_accel_m_s2 = 0.2;    ///< pen-down acceleration
  double travel_speed_m_s = 0.05;  ///< pen-up moves (lift, travel, lower)
  double travel_accel_m_s2 = 0.4;
  /// Pen-down corners are blended by arcs that stay this close to the planned polyline.
  double corner_tolerance_m = 5e-5;
  /// A pen-up hop shorter than this (between the strokes' ends, on the paper) stays low: it
  /// rises short_hop_height_m (at most the lift) instead of the full table.pen_up_lift_m.
  double short_hop_m = 0.006;
  double short_hop_height_m = 0.003;
  double approach_speed_fraction = 0.25;  ///< joint-space approach/return, of each max speed
};

/// The safety supervisor's bounds and the controlled stop.
struct SafetyConfig {
  double tracking_error_rad = 0.15;  ///< |reference − measured| per joint
  double limit_margin_rad = 0.02;    ///< measured beyond a joint limit by more: fault
  /// Backend degraded this many cycles in a row, or its measurement older than this many
  /// cycles plus one: fault. Below backend.silent_cycles / missed_packets_fault (checked).
  int feedback_timeout_cycles = 3;
  Mark feedback_timeout_mark{1, 1};  ///< where it was given (else the top of the file)
  double stop_lift_s = 0.5;          ///< controlled stop: pen up over this time
  double stop_hold_s = 0.5;          ///< then hold this long, then (rest pose) stiffness off
  /// Where every stop that can still move the arm ends (config order, one angle per joint):
  /// the controlled stop and the end of a drawing move there in joint space before the
  /// stiffness goes. Empty: none (they end where they are).
  std::vector<double> rest_pose_rad;
  Mark rest_pose_mark{1, 1};
  /// Waypoints on the way there (safety.rest_via, at most 4), each naming some joints: the
  /// others stay where they are (NaN here). The NAO folds its elbow first so that the hand
  /// leaves the table upwards, not through it.
  std::vector<std::vector<double>> rest_via_rad;
  /// Where a pen change or a refill parks the arm while the operator works (config order):
  /// reached by the rest pose's waypoints. Empty: the rest pose, else where the arm started.
  std::vector<double> pen_change_pose_rad;
  /// Position backends: the stiffness ramps from at most fault_hold_stiffness to 0 over this
  /// long when the backend deactivates (after the rest pose, or at once after a fault the
  /// controller cannot act through).
  double stiffness_ramp_down_s = 2.0;
  double fault_hold_stiffness = 0.4;
};

/// The table reaches this far beyond the drawing region towards the robot (table frame y): the
/// rest-pose check and the simulators' table use it.
inline constexpr double kTableEdgeMarginM = 0.01;

/// The drawing surface, in the table frame.
struct TableConfig {
  double x_min_m = 0, x_max_m = 0;  ///< reachable rectangle
  double y_min_m = 0, y_max_m = 0;
  double drawing_height_m = 0;  ///< z of the paper surface (pen touching)
  double pen_up_lift_m = 0;     ///< pen-up moves are this much above the surface
};

struct PointPair {
  std::array<double, 3> table_m{};
  std::array<double, 3> robot_m{};
};

std::string_view to_string(kinematics::CalibrationMethod m);

/// Table→robot calibration: a 3×4 affine transform [A | t] (p_robot = A·p_table + t), given
/// directly, or the point pairs to fit it from (kinematics/ does the fit).
struct CalibrationConfig {
  std::optional<std::array<std::array<double, 4>, 3>> table_to_robot;
  std::vector<PointPair> point_pairs;
  kinematics::CalibrationMethod method = kinematics::CalibrationMethod::lsq;
};

/// real: the loop's own timer on the monotonic clock, or the backend's tick where it paces the
/// loop (NAO, docs/architecture.md); virtual: lock-step simulation time.
enum class ClockMode { real, virtual_clock };
std::string_view to_string(ClockMode m);

/// What to do when the OS refuses real-time settings (SCHED_FIFO, affinity, mlockall).
enum class PermissionPolicy { warn, refuse };
std::string_view to_string(PermissionPolicy p);

struct OverrunConfig {
  /// Leaky bucket: +1 per overrun, drains fault_after/window_cycles per on-time cycle; the loop
  /// faults when it holds fault_after (about fault_after overruns within window_cycles).
  int fault_after = 5;
  int window_cycles = 100;
};

struct LoopConfig {
  double period_s = 0.01;
  int priority = 0;         ///< SCHED_FIFO priority 1..99; 0 leaves the default scheduler
  int cpu = -1;             ///< CPU to pin the loop thread to; -1 leaves it free
  bool lock_memory = true;  ///< mlockall and prefault before the loop starts
  PermissionPolicy on_permission_denied = PermissionPolicy::warn;
  ClockMode clock = ClockMode::real;
  Mark clock_mark{1, 1};  ///< where clock was given (else the top of the file)
  OverrunConfig overrun;
};

/// The pen tip relative to the hand point (HandOffsetX along the forearm axis), in the wrist
/// frame: x along the forearm, z perpendicular in the arm's plane.
struct ToolConfig {
  std::array<double, 3> pen_offset_m{0, 0, 0};
};

/// The backend block: config/ knows only where it is; its settings are the backend's own,
/// read by hal/ (hal/backends/setup.hpp).
struct BackendBlock {
  std::string type;  ///< backend.type as written
  Mark mark;         ///< the block's key
};

struct RobotConfig {
  std::string source_file;
  std::string name;
  ArmConfig arm;
  std::vector<JointConfig> joints;  ///< in chain order
  TableConfig table;
  CalibrationConfig calibration;
  LoopConfig loop;
  BackendBlock backend;
  ToolConfig tool;
  MotionConfig motion;
  SafetyConfig safety;
  FeedforwardConfig feedforward;

  /// The joint named `name`, or null.
  [[nodiscard]] const JointConfig* joint(std::string_view name) const;
  /// Joints without hold_rad, i.e. the ones the model drives.
  [[nodiscard]] std::size_t driven_joint_count() const;
  /// Where the model's joints are in `joints` (the loader checked the roles).
  [[nodiscard]] kinematics::JointLayout layout() const {
    return kinematics::joint_layout(joints.size());
  }
};

/// The part of `sketchd --check`'s line that config knows (everything but the backend).
std::string summary(const RobotConfig& cfg, std::string_view backend);

}  // namespace sketchbot::config
