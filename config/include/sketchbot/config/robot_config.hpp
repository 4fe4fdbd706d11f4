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

namespace sketchbot::config {

/// Most joints any model or backend handles; fixed-size arrays in the loop use it.
inline constexpr std::size_t kMaxJoints = 8;

/// The five NAO right-arm joints, in chain order.
inline constexpr std::array<std::string_view, 5> kNaoRightArmJoints = {
    "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"};

/// The three joints the reduced models drive (and the drawing IK solves for), in order.
inline constexpr std::array<std::string_view, 3> kDrivenJoints = {"RShoulderPitch", "RShoulderRoll",
                                                                  "RElbowRoll"};

enum class ArmModel {
  /// Exact reduced 3-DOF model (yaw + planar two-link; l1 includes ElbowOffsetY). Drives
  /// RShoulderPitch, RShoulderRoll, RElbowRoll; holds RElbowYaw at 0 and RWristYaw.
  nao_right_arm_reduced,
  /// The paper's reduced variant (l1 = UpperArmLength, ElbowOffsetY folded into the shoulder).
  /// Off by up to 18.5 mm; kept only to reproduce the paper.
  nao_right_arm_reduced_paper,
  /// The full 5-DOF chain (paper Table 1, corrected).
  nao_right_arm_5dof,
};
std::string_view to_string(ArmModel m);

/// NAO arm dimensions (metres). Official H25 V4/V5 values in config/loopback.yaml.
struct NaoArmGeometry {
  double shoulder_offset_y_m = 0;
  double shoulder_offset_z_m = 0;
  double upper_arm_length_m = 0;
  double elbow_offset_y_m = 0;
  double lower_arm_length_m = 0;
  double hand_offset_x_m = 0;
};

struct ArmConfig {
  ArmModel model = ArmModel::nao_right_arm_reduced;
  NaoArmGeometry geometry;
};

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

/// The reply layout of an MIT-protocol actuator (docs/can.md).
enum class MitVariant { katz, cubemars, damiao };
std::string_view to_string(MitVariant v);

/// An MIT-protocol actuator as it is configured: its model name, reply variant and the ranges
/// its fields are scaled over (these must equal the actuator's own settings).
struct ActuatorConfig {
  std::string model;  ///< for messages, e.g. "AK80-9"
  MitVariant variant = MitVariant::cubemars;
  std::array<double, 2> position_rad{-12.5, 12.5};
  std::array<double, 2> velocity_rad_s{-65, 65};
  std::array<double, 2> torque_nm{-18, 18};
  std::array<double, 2> kp{0, 500};
  std::array<double, 2> kd{0, 5};
};

/// The simulated actuator behind a joint (loopback backend, sketch-sim). Values are at the
/// actuator's output shaft, where the MIT law acts; initial_rad is a joint angle.
struct SimActuatorConfig {
  double inertia_kg_m2 = 0;
  double viscous_nm_s_rad = 0;
  double coulomb_nm = 0;
  double torque_limit_nm = 0;
  double gravity_nm = 0;  ///< pendulum load amplitude: τ = −G·sin(p − gravity_zero)
  double gravity_zero_rad = 0;
  std::uint32_t encoder_counts_per_rev = 0;  ///< 0 = ideal encoder
  std::optional<double> initial_rad;         ///< joint angle at start (default hold_rad or 0)
};

struct JointConfig {
  std::string name;
  Mark mark;  ///< where the joint's entry starts, for later messages
  double min_rad = 0;
  double max_rad = 0;
  double max_speed_rad_s = 0;
  PidGains pid;
  /// Joints the model does not drive are held at this angle.
  std::optional<double> hold_rad;
  /// Backend ids: the CAN id commands go to, and the id replies come back on.
  std::optional<std::uint32_t> can_id;
  std::optional<std::uint32_t> can_reply_id;
  int direction = 1;        ///< +1 or -1: actuator angle = direction·(joint angle)·gear + offset
  double offset_rad = 0;    ///< actuator angle at joint angle 0
  double gear_ratio = 1.0;  ///< actuator turns per joint turn
  std::optional<ActuatorConfig> actuator;  ///< CAN backends
  std::optional<SimActuatorConfig> sim;    ///< loopback backend, sketch-sim
  /// Effort backends with an impedance law (MIT): the actuator's own stiffness and damping
  /// around the reference the loop sends (joint units: N·m/rad, N·m·s/rad); the PID's effort
  /// is added as feed-forward. 0, 0: pure effort.
  double impedance_kp = 0;
  double impedance_kd = 0;
  /// Position backends (NAO): the stiffness the joint is driven with, 0..1.
  double stiffness = 1.0;
};

/// How the timed path moves the pen (table frame).
struct MotionConfig {
  double draw_speed_m_s = 0.02;    ///< pen-down cruise speed
  double draw_accel_m_s2 = 0.2;    ///< pen-down acceleration
  double travel_speed_m_s = 0.05;  ///< pen-up moves (lift, travel, lower)
  double travel_accel_m_s2 = 0.4;
  double junction_deviation_m = 2e-4;     ///< corner speed rule (GRBL): larger = faster corners
  double approach_speed_fraction = 0.25;  ///< joint-space approach/return, of each max speed
};

/// The safety supervisor's bounds and the controlled stop.
struct SafetyConfig {
  double tracking_error_rad = 0.15;  ///< |reference − measured| per joint
  double limit_margin_rad = 0.02;    ///< measured beyond a joint limit by more: fault
  /// Backend degraded this many cycles in a row, or its measurement older than this many
  /// cycles plus one: fault. Below backend.silent_cycles / missed_packets_fault (checked).
  int feedback_timeout_cycles = 3;
  double stop_lift_s = 0.5;  ///< controlled stop: pen up over this time
  double stop_hold_s = 0.5;  ///< then hold this long, then stiffness off
};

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

enum class CalibrationMethod { four_point, lsq, rigid };
std::string_view to_string(CalibrationMethod m);

/// Table→robot calibration: a 3×4 affine transform [A | t] (p_robot = A·p_table + t), given
/// directly, or the point pairs to fit it from (kinematics/ does the fit).
struct CalibrationConfig {
  std::optional<std::array<std::array<double, 4>, 3>> table_to_robot;
  std::vector<PointPair> point_pairs;
  CalibrationMethod method = CalibrationMethod::lsq;
};

enum class ClockMode { real, virtual_clock, backend };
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
  OverrunConfig overrun;
};

enum class BackendType { loopback, socketcan, nao, mock };
std::string_view to_string(BackendType t);
enum class NaoInterface { dcm, lola };
std::string_view to_string(NaoInterface i);

/// The mock backend (hal/mock/): an ideal actuator that is where it was last commanded, with
/// explicit, scheduled faults for tests and timing runs. Cycles count from 0 (the first read).
struct MockBackendConfig {
  bool position_interface = false;  ///< command interface: effort (default) or position
  bool hardware_pacing = false;     ///< read() waits for the mock's own tick (like DCM/LoLA)
  double tick_s = 0.01;             ///< hardware pacing: the tick period
  double tick_jitter_s = 0;         ///< hardware pacing: each tick moves by up to ± this
  double write_delay_s = 0;         ///< write() takes this much longer...
  int delay_from_cycle = 0;         ///< ...from this cycle...
  int delay_cycles = 0;             ///< ...for this many cycles (0: every cycle from there on)
  int drop_from_cycle = -1;         ///< replies lost (read() degraded, state kept) from here...
  int drop_cycles = 1;              ///< ...for this many cycles
  int drop_every = 0;               ///< and every N-th reply (0: none)
  int read_fault_at_cycle = -1;     ///< read() says fault from this cycle on (-1: never)
  int write_fault_at_cycle = -1;    ///< write() says fault from this cycle on (-1: never)
  bool fail_activate = false;       ///< activate() fails
  bool fail_deactivate = false;     ///< deactivate() fails
};

enum class DcmLink { fake, naoqi };

/// The NAO backends (hal/nao/, docs/nao.md).
struct NaoBackendConfig {
  double stiffness_ramp_s = 1.0;   ///< stiffness ramps on activate and deactivate
  int missed_packets_fault = 5;    ///< LoLA packets / DCM cycles missed in a row: fault
  double connect_timeout_s = 5.0;  ///< LoLA: how long activate() waits for the socket
  /// Joints the arm does not drive, by NAO name, held at their start position with this
  /// stiffness; every joint not listed is limp (stiffness 0) at its measured position.
  std::vector<std::pair<std::string, double>> other_joints;
  /// DCM: the in-process DCM fake (hal/nao/sim/), or the real DCM from inside NAOqi.
  DcmLink dcm_link = DcmLink::fake;
  double dcm_fake_lag_s = 0.02;   ///< the fake's servo time constant
  int dcm_fake_delay_cycles = 1;  ///< the fake's command → motion delay
};

/// A fault the loopback backend's simulator injects (docs/reliability.md): the same kinds as
/// sketch-sim's --fault, plus a shifted encoder.
enum class SimFaultKind : std::uint8_t {
  silent,          ///< the joint neither applies nor answers
  stuck_encoder,   ///< the reported position freezes
  garbage,         ///< unparseable replies
  nan,             ///< the state turns NaN
  late,            ///< replies delay_s late
  wrong_id,        ///< replies carry another id
  bus_off,         ///< the bus goes off (delay_s: restart after; 0 never)
  encoder_offset,  ///< the reported position is offset_rad off (a slipped encoder)
};
struct SimFaultConfig {
  SimFaultKind kind = SimFaultKind::silent;
  std::string joint;               ///< "" for bus_off
  std::uint64_t after_frames = 0;  ///< active once the joint (bus: the sim) received this many
  double delay_s = 0;
  double offset_rad = 0;
  Mark mark;
};

struct BackendConfig {
  BackendType type = BackendType::loopback;
  /// loopback: "inprocess" for the embedded bus, or a CAN interface name (e.g. vcan0).
  std::string loopback_bus = "inprocess";
  /// socketcan: the interface to bind (e.g. can0, vcan0).
  std::string socketcan_interface;
  /// nao: which interface, and LoLA's Unix socket.
  NaoInterface nao_interface = NaoInterface::dcm;
  std::string lola_socket = "/tmp/robocup";
  NaoBackendConfig nao;
  // CAN backends (loopback, socketcan):
  int silent_cycles = 5;           ///< cycles without a reply that make a joint's fault
  double reply_timeout_s = 0.002;  ///< how long a slot waits for its replies
  double bitrate_bit_s = 1e6;      ///< the bus's bit rate, for the bus-load figure
  std::string record_candump;      ///< record the traffic to this candump log ("" = off)
  // loopback:
  double sim_substep_s = 0.0005;           ///< the simulator's integration sub-step
  std::vector<SimFaultConfig> sim_faults;  ///< injected at configure()
  MockBackendConfig mock;
};

/// The pen tip relative to the hand point (HandOffsetX along the forearm axis), in the wrist
/// frame: x along the forearm, z perpendicular in the arm's plane.
struct ToolConfig {
  std::array<double, 3> pen_offset_m{0, 0, 0};
};

struct RobotConfig {
  std::string source_file;
  std::string name;
  ArmConfig arm;
  std::vector<JointConfig> joints;  ///< in chain order
  TableConfig table;
  CalibrationConfig calibration;
  LoopConfig loop;
  BackendConfig backend;
  ToolConfig tool;
  MotionConfig motion;
  SafetyConfig safety;

  /// The joint named `name`, or null.
  [[nodiscard]] const JointConfig* joint(std::string_view name) const;
  /// Joints without hold_rad, i.e. the ones the model drives.
  [[nodiscard]] std::size_t driven_joint_count() const;
};

/// One line describing the set-up (what `sketchd --check` prints).
std::string summary(const RobotConfig& cfg);

}  // namespace sketchbot::config
