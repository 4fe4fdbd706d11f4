// One cycle of the controller and its safety supervisor, between the backend's read and write.
//
// Phases: approach (a joint-space move from where the arm stands to the path's start, at a
// fraction of each joint's speed limit) → draw (the timed path: table → robot → IK, central
// differences for the reference rates) → return (joint space, to safety.rest_pose, or back
// where it started when there is none) → done.
// Each phase is a type with its own state, held in a std::variant (no allocation); its
// reference() gives the cycle's reference and names the phase that follows it.
// Each cycle the supervisor checks, in this order: the backend's status (fault), feedback
// (degraded for safety.feedback_timeout_cycles in a row, or the oldest measurement older than
// that many periods plus one), NaN/inf in the measurement, joint
// limits (± safety.limit_margin_rad), the tracking error (safety.tracking_error_rad), the
// loop's overrun escalation, and a stop request (a signal). A fault the loop can still
// act on (limits, tracking, overrun, stop request, IK failure) starts the controlled stop:
// while the pen is over the paper (draw, pause, touch-off) it rises straight up, wherever it
// is (on the paper, in a hop, a pause's lift, a touch-off's retract), to at least
// table.pen_up_lift_m above the paper (lift_time(): stop_lift_s for a whole lift, never faster
// than the travel limits allow, so stop_lift_s 0 lifts too), then it holds
// safety.stop_hold_s, then moves to
// safety.rest_pose in joint space (when the set-up has one), then finish; one it
// cannot (backend, feedback, NaN) finishes at once, and so does a new fault raised during a
// controlled stop (another check, or the same check on another joint). When step() returns false
// the caller deactivates the backend (stiffness off): that is the safe state every stop ends in.
// Per joint a PID (pid.hpp) closes the loop: effort backends get the reference, its rate and
// the configured impedance gains plus the PID's effort; position backends the reference plus
// the PID's correction, at the joint's stiffness. step() is real-time safe: no allocation, no
// exceptions, no I/O. Everything it needs of the set-up is in a ControllerModel, built once at
// start-up; the controller keeps only state.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <type_traits>
#include <variant>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/core/rt_annotations.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/log_format.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/pid.hpp"
#include "sketchbot/rt/supervisor.hpp"

namespace sketchbot::rt {

using motion::LogRecord;
using motion::PathGeometry;
using motion::PathSample;
using motion::Phase;
using motion::TimedPath;

/// What the controller needs of one joint.
struct ControlledJoint {
  std::string name;
  double min_rad = 0, max_rad = 0;
  double max_speed_rad_s = 0;
  config::PidGains pid;
  double hold_rad = 0;                        ///< where a joint the model does not drive is held
  double impedance_kp = 0, impedance_kd = 0;  ///< effort backends with an impedance law
  double stiffness = 1.0;                     ///< position backends
  config::JointConfig::Model model;           ///< for the torque feed-forward
};

/// The controller's immutable model of a set-up: joints, limits, gains, which joints the IK
/// drives, the supervisor's thresholds. Built once at start-up.
struct ControllerModel {
  std::vector<ControlledJoint> joints;  ///< config order
  std::array<int, 3> driven{};          ///< index of each driven joint (the model's layout)
  double approach_speed_fraction = 0.25;
  /// The reference's rates in the command: its lead, and (effort backends) the joints' model
  /// torques (config::FeedforwardConfig; all 0: off).
  config::FeedforwardConfig feedforward;
  SupervisorLimits supervisor;  ///< the safety block and the joints' limits
  double stop_lift_s = 0.5;
  double stop_hold_s = 0.5;
  /// motion: the pen's limits, which the stop's and the pause's lifts and the pause's ramps
  /// keep to.
  double draw_accel_m_s2 = 0.2;
  double travel_speed_m_s = 0.05, travel_accel_m_s2 = 0.4;
  /// safety.rest_pose: where a drawing's end and every controlled stop take the arm before the
  /// backend is deactivated (joint space, config order).
  bool has_rest = false;
  std::array<double, hal::kMaxJoints> rest_rad{};
  /// safety.rest_via: waypoints before it; NaN keeps a joint where it is.
  std::size_t rest_via_count = 0;
  std::array<std::array<double, hal::kMaxJoints>, 4> rest_via{};
  /// safety.pen_change_pose: where pen changes and refills park the arm.
  bool has_change_pose = false;
  std::array<double, hal::kMaxJoints> change_rad{};

  /// From a set-up; fails when it has more joints than a backend can drive, or its joint list
  /// does not fit the arm model.
  static Result<ControllerModel> from(const config::RobotConfig& cfg);
};

/// What the loop gives the controller each cycle, besides the measured state.
struct CycleInput {
  double t_s = 0;           ///< controller time: 0 at start, dt_s more after each cycle
  double dt_s = 0.01;       ///< this cycle's length
  std::int64_t now_ns = 0;  ///< the cycle's time on the loop's clock, against which the
                            ///< state's stamp is aged (0: not checked)
  hal::Status status = hal::Status::ok;  ///< what the backend's read() said
  bool stop_requested = false;           ///< SIGINT/SIGTERM: the controlled stop
  bool overrun_fault = false;            ///< the loop's overrun escalation tripped
  /// A pause is wanted (SIGUSR1 or a key toggles it): while drawing, the pen slows to rest
  /// along the path (a cosine ramp of the path's time rate whose own deceleration is at most
  /// half the draw or travel acceleration and half each joint's), rises straight up to at
  /// least one lift above the paper and the arm holds; once it is no longer wanted the pen is
  /// lowered there (landing at rest), and the path speeds up again by the same ramp. Outside
  /// the drawing it waits for the drawing to start.
  bool pause_requested = false;
  /// The loop froze this long before this cycle (LoopOptions::stall_fault_ns; 0: it did not):
  /// told apart in describe(), it comes with overrun_fault.
  std::int64_t stalled_ns = 0;
  bool button_stop = false;  ///< the robot's button held (a long press): the controlled stop
};

/// How far a drawing got, in the plan's own stroke numbers: what `sketchd --resume` continues
/// from. Strokes [0, completed) were drawn whole; when `in_stroke`, stroke `completed` was left
/// with the pen at `x_m, y_m` on the piece starting at its point `point` (an arc: its corner).
struct Progress {
  int completed = 0;
  int changes = 0;         ///< pen changes and refills begun
  double changed_s = 0;    ///< how much later the drawing ends for them (parking, waiting)
  bool at_change = false;  ///< it stopped during one (the next stroke wants the new pen)
  bool in_stroke = false;
  int point = 0;
  double x_m = 0, y_m = 0;
  bool finished = false;  ///< the whole path ran to its end
  double paused_s = 0;    ///< how much later the drawing ends for its pauses (ramps included)
  int pauses = 0;
};

/// Where a drawing parks the arm and waits for the operator (sketchd): after a pen's last
/// stroke when the next stroke wants another pen, and for a refill (--refill-every-m). The
/// pen is lifted straight up from the stroke's end, the arm goes to safety.pen_change_pose
/// (else the rest pose; else it waits kChangeRiseM higher, straight above) by the rest pose's
/// waypoints, and waits until
/// the pause is toggled (p, SIGUSR1, the live page, the robot's button); then it comes back
/// by the same waypoints to the top of the hop that follows and goes on along it, speeding
/// up from rest. The new pen never touches the old stroke.
struct DrawStop {
  int after_stroke = 0;  ///< in the run's plan's numbers (0: after its first stroke)
  bool refill = false;   ///< a refill, not a pen change
};
inline constexpr std::size_t kMaxDrawStops = 256;
struct DrawStops {
  std::size_t count = 0;
  std::array<DrawStop, kMaxDrawStops> at{};
};

/// The touch-off (sketchd --touch-off): instead of drawing, the pen is lowered slowly at each
/// point from one lift above the configured paper until it meets something, and the height is
/// measured there. Contact: the measured pen tip's lag behind the falling reference (its mean
/// over the last 0.1 s) grows by more than `threshold_m` over its mean 0.8–1.4 s before (in
/// free air: a slowly changing offset such as a gravity sag), three cycles in a row. The
/// height: where the line the measured tip followed in free air meets the line it follows
/// since (pressing into a compliant surface, it still sinks slowly). The first 1.4 s of each
/// descent (2.8 mm at the default speed) must be in free air.
inline constexpr std::size_t kMaxProbePoints = 8;
struct ProbeOptions {
  std::size_t count = 0;  ///< probe points (0: draw the plan instead)
  std::array<std::array<double, 2>, kMaxProbePoints> xy_m{};
  double speed_m_s = 0.002;     ///< the descent
  double below_m = 0.010;       ///< how far below the configured paper it may go
  double threshold_m = 0.0004;  ///< the lag beyond free air's that is contact
  double travel_m_s = 0.02;     ///< between the points, one lift above the paper
};
struct ProbeResult {
  double x_m = 0, y_m = 0;
  bool found = false;
  double z_m = 0;         ///< the measured pen tip at contact (table frame)
  double baseline_m = 0;  ///< measured − reference in free air, on the way down
};

class Controller {
 public:
  /// The touch-off's contact test looks back kProbeFreeAirS over the descent's cycles, which
  /// a history of kProbeHistory holds down to a period of kProbeFreeAirS / kProbeHistory
  /// (0.7 ms); sketchd --touch-off checks the set-up's period against it.
  static constexpr double kProbeFreeAirS = 1.4;
  static constexpr std::size_t kProbeHistory = 2048;
  /// A stop for the operator on a set-up with neither safety.pen_change_pose nor a rest pose
  /// waits straight above the stroke's end, this much above the lift (less where the arm
  /// cannot reach so high; set_stops finds how much).
  static constexpr double kChangeRiseM = 0.02;
  /// All three must outlive the controller.
  /// `stroke_base` is added to every stroke number the controller reports (the log, the
  /// progress): a resumed run draws a plan whose first stroke is the original's stroke_base.
  Controller(const ControllerModel& model, const PathGeometry& g, const TimedPath& path,
             hal::CommandInterface interface, int stroke_base = 0);

  /// Start-up, after the backend's first read: plans the approach and the return from the
  /// measured state. Fails (with the reason) when the state is not usable.
  Result<> start(const hal::JointState& s);

  /// One cycle at controller time t_s (0 at start, dt_s after each cycle). Fills `cmd` and
  /// `rec`. Returns false once finished (the caller deactivates the backend). The first call
  /// starts the approach from the state it is given (bumpless: the arm may have moved since
  /// start(), e.g. sagged while its actuators were limp).
  bool step(const CycleInput& in, const hal::JointState& s, hal::JointCommand& cmd,
            LogRecord& rec) noexcept SKETCHBOT_NONBLOCKING;

  [[nodiscard]] Phase phase() const noexcept { return kind(phase_); }
  /// Held for a person: a pause holding, or parked at a pen change or refill.
  [[nodiscard]] bool waiting_for_operator() const noexcept {
    if (const auto* p = std::get_if<Pause>(&phase_)) return p->stage == Pause::Stage::holding;
    if (const auto* c = std::get_if<Change>(&phase_)) return c->stage == Change::Stage::waiting;
    return false;
  }
  [[nodiscard]] StopReason reason() const noexcept { return reason_; }
  /// The joint a limit or tracking fault concerns (config order), or -1.
  [[nodiscard]] int fault_joint() const noexcept { return fault_joint_; }
  /// What happened, for the exit message (not real-time safe).
  [[nodiscard]] std::string describe() const;
  [[nodiscard]] double total_time_s() const noexcept { return t_return_end_; }
  /// How far the drawing got (read after the loop; not real-time safe to call concurrently).
  [[nodiscard]] Progress progress() const noexcept;
  /// Touch-off instead of drawing: set before start(). The path must start above the first
  /// point (sketchd builds it from the points as dots).
  void set_probe(const ProbeOptions& o) noexcept { probe_ = o; }
  /// The drawing's stops for the operator, in stroke order: set before start(). Fails for a
  /// stop after the last stroke, out of order, or after a stroke with no hop after it.
  Result<> set_stops(const DrawStops& stops);
  /// The touch-off's points so far, in order (after the loop).
  [[nodiscard]] std::size_t probes_done() const noexcept { return probe_done_; }
  [[nodiscard]] const ProbeResult& probe_result(std::size_t i) const noexcept {
    return probe_results_[i];
  }
  [[nodiscard]] std::size_t joint_count() const noexcept { return n_; }

 private:
  using Joints = std::array<double, hal::kMaxJoints>;
  // A cycle's reference: the joints, their rates, the stroke under way and the pen.
  struct Reference {
    Joints q{}, qd{}, qdd{};  ///< the joints, their rates and accelerations (0 where unknown)
    int stroke = -1;
    bool pen_down = false;
  };

  // The phases, held in phase_ (controller_phases.hpp has their cycles). Each is a type with
  // its own state; reference() gives the cycle's reference, and when the phase is done it
  // names the next one (next()), which takes over after the cycle's reference.
  struct Approach {  // joint space, from where the arm stands, by legs, to the path's start
    static constexpr Phase kPhase = Phase::approach;
    std::array<Joints, 6> legs{};  ///< the rest pose's waypoints backwards, then the start
    std::array<double, 6> T{};
    std::size_t count = 0;
    double t0 = 0;
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct Draw {  // the timed path through the IK; the pause's ramp slows it to rest
    static constexpr Phase kPhase = Phase::draw;
    enum class Ramp : std::uint8_t { none, slowing, speeding };
    Ramp ramp = Ramp::none;
    bool after_change = false;  ///< the speeding ramp after a stop: its time is the stop's
    double t0 = 0, T = 0;
    double need_s = 0;  ///< ramp_time() of the path where the last cycle sampled it
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
    // The path's time rate this cycle (1 when there is no ramp).
    double rate(double t) noexcept;
    // Starts, reverses or runs the ramp, sets this cycle's path-time rate and shifts the
    // path's times by what it loses. True when the pen has come to rest and the pause proper
    // has begun.
    bool ramp_step(Controller& c, bool wanted, double t, double dt, double& rate) noexcept;
  };
  struct Pause {  // lift where the pen came to rest, hold, lower there, go on from that time
    static constexpr Phase kPhase = Phase::pause;
    enum class Stage : std::uint8_t { lifting, holding, lowering };
    Draw draw;  ///< the drawing as it paused (its ramp speeds it up again)
    Stage stage = Stage::holding;
    bool lifts = false;
    double t0 = 0, tp = 0, began = 0;
    double dz = 0, T = 0;  ///< its lift: how far up, over how long
    Eigen::Vector3d from = Eigen::Vector3d::Zero();
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct Change {  // a pen change or refill: up, park, wait, back to the hop, go on
    static constexpr Phase kPhase = Phase::change;
    enum class Stage : std::uint8_t { lifting, parking, waiting, returning };
    Stage stage = Stage::lifting;
    std::size_t stop = 0;  ///< which of the stops
    double t0 = 0, T = 0, dz = 0;
    Eigen::Vector3d from = Eigen::Vector3d::Zero();
    std::array<Joints, 6> legs{};
    std::size_t count = 0, leg = 0;
    Joints leg_from{};
    double need_s = 0;  ///< the speeding ramp's time where it goes on
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
    // The joint-space legs: from leg_from through legs[0..count); true once at the last.
    bool follow(Controller& c, double t, Reference& r) noexcept;
  };
  struct Probe {  // the touch-off: descend until contact, retract, travel to the next point
    static constexpr Phase kPhase = Phase::probe;
    enum class Stage : std::uint8_t { descend, retract, travel };
    std::size_t i = 0;  ///< the point under way
    Stage stage = Stage::descend;
    double t0 = 0, T = 0;
    int hits = 0;
    bool missed = false;
    Eigen::Vector3d from = Eigen::Vector3d::Zero(), to = Eigen::Vector3d::Zero();
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
    void move(Controller& c, Stage s, const Eigen::Vector3d& to, double speed, double t) noexcept;
  };
  struct Return {  // joint space back where it started (no rest pose), or to the rest pose
    static constexpr Phase kPhase = Phase::ret;
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct StopLift {  // the controlled stop: the pen straight up to one lift above the paper
    static constexpr Phase kPhase = Phase::stop_lift;
    double t0 = 0, dz = 0, T = 0;
    Eigen::Vector3d from = Eigen::Vector3d::Zero();
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct StopHold {  // hold: safety.stop_hold_s after a stop, 0.2 s after a drawing
    static constexpr Phase kPhase = Phase::stop_hold;
    double t0 = 0;
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct Rest {  // joint space to safety.rest_pose, by its waypoints
    static constexpr Phase kPhase = Phase::rest;
    std::array<Joints, 5> legs{};
    std::size_t count = 0, leg = 0;
    Joints from{};
    double t0 = 0, T = 0;
    void reference(Controller& c, const CycleInput& in, const Joints& measured,
                   Reference& r) noexcept;
  };
  struct Finished {  // the caller deactivates the backend
    static constexpr Phase kPhase = Phase::finished;
    void reference(Controller&, const CycleInput&, const Joints&, Reference&) noexcept {}
  };
  using PhaseState = std::variant<Approach, Draw, Pause, Change, Probe, Return, StopLift, StopHold,
                                  Rest, Finished>;
  static Phase kind(const PhaseState& p) noexcept {
    return std::visit([](const auto& x) { return std::decay_t<decltype(x)>::kPhase; }, p);
  }
  // The phase after this cycle's reference (set by the phase, or by a stop).
  void next(const PhaseState& p) noexcept {
    next_ = p;
    has_next_ = true;
  }
  // The phase as it will be: the next one if one is named.
  Phase pending() const noexcept { return kind(has_next_ ? next_ : phase_); }
  void take_next() noexcept {
    if (has_next_) phase_ = next_;
    has_next_ = false;
  }

  // Starts the controlled stop; true when a stop is already under way and this new fault
  // escalates it to finish at once.
  bool begin_stop(StopReason r, int joint, double t) noexcept;
  bool finish(StopReason r, int joint, hal::JointCommand& cmd) noexcept;
  // step() without the finishing row's log fields: supervisor → phase → PID → command and
  // log row.
  bool cycle(const CycleInput& in, const hal::JointState& s, hal::JointCommand& cmd,
             LogRecord& rec) noexcept;
  // The first cycle starts the approach where the arm is now.
  void anchor(double t, const hal::JointState& s) noexcept;
  bool command(const Reference& r, const hal::JointState& s, double dt, hal::JointCommand& cmd,
               LogRecord& rec, int& bad) noexcept;
  // Joint-space move q0 → q1 over T: cosine profile (its rates and accelerations too).
  void joint_move(const Joints& q0, const Joints& q1, double T, double tau, Joints& q, Joints& qd,
                  Joints& qdd) const noexcept;
  double move_time(const Joints& q0, const Joints& q1) const;
  // The legs to the rest pose from q (waypoints resolved against it); returns their count.
  std::size_t rest_legs(const Joints& q, std::array<Joints, 5>& legs) const noexcept;
  // The legs to where a stop parks the arm (safety.pen_change_pose, else the rest pose, both
  // by the rest pose's waypoints resolved against q); 0 without either (it waits above).
  std::size_t park_legs(const Joints& q, std::array<Joints, 5>& legs) const noexcept;
  // A pause is wanted: the toggle (CycleInput::pause_requested) against its level when the
  // operator last went on from a stop.
  bool pause_wanted(const CycleInput& in) const noexcept {
    return in.pause_requested != pause_polarity_;
  }
  double rest_time(const Joints& q) const;
  void begin_rest(double t) noexcept;
  // How long a straight-up move of the pen by dz takes (a cosine profile): stop_lift_s for a
  // whole lift, and no less than the travel speed and acceleration allow.
  double lift_time(double dz) const noexcept;
  // The height a stop or a pause lifts the pen to: one lift above the paper.
  double clear_z() const noexcept { return g_.drawing_height_m + g_.lift_m; }
  // How long the ramp from the path's speed v and joint rates qd (at full rate) to rest, or
  // back, takes.
  double ramp_time(bool pen_down, double v_m_s, const Joints& qd) const noexcept;
  // The approach's legs from q_home_: the rest pose's waypoints backwards (resolved against
  // the path's start) when the set-up has them, then the start. Returns the total time.
  double plan_approach(Approach& a);
  // The joints that put the pen at table point p (IK from the last solution): the reference
  // follows (seed, q, ref_table_). False, changing nothing, when p has no solution.
  bool reach(const Eigen::Vector3d& p, Joints& q) noexcept;
  // Driven → all joints (held ones at their angles).
  void expand(const kinematics::DrivenJoints& d, Joints& q) const noexcept;
  Eigen::Vector3d table_of(const Joints& q) const noexcept;
  // The touch-off's contact test over the descent's recent cycles: the mean lag, and the line
  // z = a + b·t through the measured z, over the cycles in [t0, t1].
  double probe_mean_lag(double t0, double t1) const noexcept;
  bool probe_line(double t0, double t1, double& a, double& b) const noexcept;

  const ControllerModel& m_;
  const PathGeometry& g_;
  const TimedPath& path_;
  hal::CommandInterface interface_;
  int stroke_base_ = 0;
  std::size_t n_ = 0;
  std::array<int, 3> driven_{};  ///< config index of each driven joint
  Joints hold_{};
  std::array<Pid, hal::kMaxJoints> pid_{};
  Supervisor supervisor_;
  Eigen::Matrix3d a_inv_ = Eigen::Matrix3d::Identity();  ///< robot → table
  Eigen::Vector3d t_ = Eigen::Vector3d::Zero();

  Joints q_home_{};   ///< where it started
  Joints q_start_{};  ///< the path's first point
  Joints q_end_{};    ///< the path's last point
  // When the approach, the drawing and the return end (controller time; a pause shifts them).
  double t_approach_end_ = 0, t_draw_end_ = 0, t_return_end_ = 0;

  PhaseState phase_{Approach{}};
  PhaseState next_{Finished{}};
  bool has_next_ = false;
  StopReason reason_ = StopReason::none;
  StopReason stopping_for_ = StopReason::none;  ///< the stop a new fault escalated, if any
  int fault_joint_ = -1;
  kinematics::DrivenJoints seed_ = kinematics::DrivenJoints::Zero();
  Joints ref_{};
  Eigen::Vector3d ref_table_ = Eigen::Vector3d::Zero();
  bool ref_pen_down_ = false;
  bool anchored_ = false;  ///< the first step re-anchors the approach at what it measures
  // The touch-off: its points, their results, and the descent's recent cycles (time into it,
  // lag = measured − reference z, measured z).
  ProbeOptions probe_;
  std::array<ProbeResult, kMaxProbePoints> probe_results_{};
  std::size_t probe_done_ = 0;
  std::array<double, kProbeHistory> ph_t_{}, ph_lag_{}, ph_z_{};
  std::size_t ph_n_ = 0;
  // The last path sample drawn: where a stopped drawing got to.
  double tp_last_ = 0;
  int seg_last_ = -1, stroke_last_ = -1;
  bool path_done_ = false;
  double paused_s_ = 0;
  int pauses_ = 0;
  // The stops (set_stops): when the pen is at rest at the stroke's end (path time), the lift
  // segment there, and the top of the hop after it (where the drawing goes on).
  std::size_t stop_count_ = 0, next_stop_ = 0;
  std::array<double, kMaxDrawStops> stop_t_{}, stop_top_t_{};
  std::array<double, kMaxDrawStops> stop_rise_{};  ///< above the lift, without a park pose
  std::array<int, kMaxDrawStops> stop_seg_{};
  bool pause_polarity_ = false;
  bool at_change_ = false;
  int changes_ = 0;
  double changed_s_ = 0;
  std::int64_t stalled_ns_ = 0;  ///< the freeze that started the stop, if one did
};

}  // namespace sketchbot::rt
