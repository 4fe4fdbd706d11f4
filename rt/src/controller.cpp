#include "sketchbot/rt/controller.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "sketchbot/kinematics/fk.hpp"

namespace sketchbot::rt {

using Eigen::Vector3d;
using kinematics::DrivenJoints;
using kinematics::IkStatus;
using motion::table_ik;
using Joints = std::array<double, hal::kMaxJoints>;

namespace {
// The cosine profile every move of the controller follows: 0 → 1 as x goes 0 → 1, at rest at
// both ends.
double cosine_step(double x) noexcept {
  return 0.5 - 0.5 * std::cos(std::numbers::pi * x);
}
}  // namespace

Result<ControllerModel> ControllerModel::from(const config::RobotConfig& cfg) {
  if (cfg.joints.size() > hal::kMaxJoints) {
    return fail("the controller drives at most " + std::to_string(hal::kMaxJoints) +
                " joints; the set-up has " + std::to_string(cfg.joints.size()));
  }
  ControllerModel m;
  const kinematics::JointLayout layout = cfg.layout();
  for (std::size_t d = 0; d < 3; ++d) {
    if (layout.driven[d] < 0 || static_cast<std::size_t>(layout.driven[d]) >= cfg.joints.size()) {
      return fail("the set-up's joint list does not fit the arm model");
    }
    m.driven[d] = layout.driven[d];
  }
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    const config::JointConfig& j = cfg.joints[i];
    ControlledJoint c;
    c.name = j.name;
    c.min_rad = j.min_rad;
    c.max_rad = j.max_rad;
    c.max_speed_rad_s = j.max_speed_rad_s;
    c.pid = j.pid;
    c.hold_rad = j.hold_rad.value_or(0.0);
    c.impedance_kp = j.impedance_kp;
    c.impedance_kd = j.impedance_kd;
    c.stiffness = j.stiffness;
    m.joints.push_back(std::move(c));
  }
  m.approach_speed_fraction = cfg.motion.approach_speed_fraction;
  SupervisorLimits& sv = m.supervisor;
  sv.joints = cfg.joints.size();
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    sv.min_rad[i] = cfg.joints[i].min_rad;
    sv.max_rad[i] = cfg.joints[i].max_rad;
  }
  sv.tracking_error_rad = cfg.safety.tracking_error_rad;
  sv.limit_margin_rad = cfg.safety.limit_margin_rad;
  sv.feedback_timeout_cycles = cfg.safety.feedback_timeout_cycles;
  sv.max_feedback_age_ns = static_cast<std::int64_t>(
      std::llround((cfg.safety.feedback_timeout_cycles + 1) * cfg.loop.period_s * 1e9));
  m.stop_lift_s = cfg.safety.stop_lift_s;
  m.stop_hold_s = cfg.safety.stop_hold_s;
  m.draw_accel_m_s2 = cfg.motion.draw_accel_m_s2;
  m.travel_speed_m_s = cfg.motion.travel_speed_m_s;
  m.travel_accel_m_s2 = cfg.motion.travel_accel_m_s2;
  m.has_rest = !cfg.safety.rest_pose_rad.empty();
  for (std::size_t i = 0; i < cfg.safety.rest_pose_rad.size() && i < hal::kMaxJoints; ++i) {
    m.rest_rad[i] = cfg.safety.rest_pose_rad[i];
  }
  m.rest_via_count = std::min<std::size_t>(cfg.safety.rest_via_rad.size(), m.rest_via.size());
  for (std::size_t k = 0; k < m.rest_via_count; ++k) {
    for (std::size_t i = 0; i < cfg.safety.rest_via_rad[k].size() && i < hal::kMaxJoints; ++i) {
      m.rest_via[k][i] = cfg.safety.rest_via_rad[k][i];
    }
  }
  return m;
}

Controller::Controller(const ControllerModel& model, const PathGeometry& g, const TimedPath& path,
                       hal::CommandInterface interface, int stroke_base)
    : m_(model),
      g_(g),
      path_(path),
      interface_(interface),
      stroke_base_(stroke_base),
      n_(model.joints.size()),
      supervisor_(model.supervisor) {
  for (std::size_t i = 0; i < n_; ++i) {
    pid_[i] = Pid(model.joints[i].pid);
    hold_[i] = model.joints[i].hold_rad;
  }
  driven_ = model.driven;
  a_inv_ = g.table_to_robot.a.inverse();
  t_ = g.table_to_robot.t;
}

void Controller::expand(const DrivenJoints& d, Joints& q) const noexcept {
  for (std::size_t i = 0; i < n_; ++i) q[i] = hold_[i];
  for (std::size_t k = 0; k < 3; ++k)
    q[static_cast<std::size_t>(driven_[k])] = d[static_cast<int>(k)];
}

Vector3d Controller::table_of(const Joints& q) const noexcept {
  DrivenJoints d;
  for (std::size_t k = 0; k < 3; ++k)
    d[static_cast<int>(k)] = q[static_cast<std::size_t>(driven_[k])];
  const Vector3d robot = kinematics::fk(g_.arm, d);
  return a_inv_ * (robot - t_);
}

double Controller::move_time(const Joints& q0, const Joints& q1) const {
  // Cosine profile: peak speed = (π/2)·Δq/T.
  double T = 0.5;
  for (std::size_t i = 0; i < n_; ++i) {
    const double vmax = m_.joints[i].max_speed_rad_s * m_.approach_speed_fraction;
    T = std::max(T, std::numbers::pi / 2 * std::abs(q1[i] - q0[i]) / vmax);
  }
  return T;
}

std::size_t Controller::rest_legs(const Joints& q, std::array<Joints, 5>& legs) const noexcept {
  Joints cur = q;
  for (std::size_t k = 0; k < m_.rest_via_count; ++k) {
    for (std::size_t i = 0; i < n_; ++i) {
      if (!std::isnan(m_.rest_via[k][i])) cur[i] = m_.rest_via[k][i];
    }
    legs[k] = cur;
  }
  legs[m_.rest_via_count] = m_.rest_rad;
  return m_.rest_via_count + 1;
}

double Controller::rest_time(const Joints& q) const {
  std::array<Joints, 5> legs{};
  const std::size_t n = rest_legs(q, legs);
  double T = 0;
  Joints from = q;
  for (std::size_t k = 0; k < n; ++k) {
    T += move_time(from, legs[k]);
    from = legs[k];
  }
  return T;
}

double Controller::plan_approach() {
  appr_count_ = 0;
  if (m_.has_rest && m_.rest_via_count > 0) {
    std::array<Joints, 5> legs{};
    const std::size_t n = rest_legs(q_start_, legs);  // L0 .. L(n-2), rest
    for (std::size_t k = n - 1; k-- > 0;) appr_[appr_count_++] = legs[k];
  }
  appr_[appr_count_++] = q_start_;
  double total = 0;
  Joints from = q_home_;
  for (std::size_t k = 0; k < appr_count_; ++k) {
    appr_T_[k] = move_time(from, appr_[k]);
    total += appr_T_[k];
    from = appr_[k];
  }
  return total;
}

void Controller::begin_rest(double t) noexcept {
  leg_count_ = rest_legs(ref_, legs_);
  leg_ = 0;
  leg_from_ = ref_;
  leg_t0_ = t;
  leg_T_ = move_time(ref_, legs_[0]);
  phase_ = Phase::rest;
}

double Controller::lift_time(double dz) const noexcept {
  if (dz <= 0) return 0;
  // A cosine profile over T peaks at (π/2)·dz/T in speed and (π²/2)·dz/T² in acceleration.
  double T = g_.lift_m > 0 ? m_.stop_lift_s * dz / g_.lift_m : 0.0;
  if (m_.travel_speed_m_s > 0) T = std::max(T, std::numbers::pi / 2 * dz / m_.travel_speed_m_s);
  if (m_.travel_accel_m_s2 > 0)
    T = std::max(T, std::numbers::pi * std::sqrt(dz / (2 * m_.travel_accel_m_s2)));
  return std::max(T, 0.05);
}

double Controller::ramp_time(bool pen_down, double v_m_s, const Joints& qd) const noexcept {
  // The rate r falls from 1 to 0 as a cosine over T: the deceleration it adds to the path's
  // own is v·|ṙ| ≤ v·π/(2T), kept to half the acceleration limit; the same for each driven
  // joint against its own limit. v and qd are the path's at full rate.
  const double a = pen_down ? m_.draw_accel_m_s2 : m_.travel_accel_m_s2;
  double T = a > 0 ? std::numbers::pi * v_m_s / a : 0.0;
  for (std::size_t k = 0; k < 3; ++k) {
    const double qa = g_.max_accel_rad_s2[k];
    const double w = std::abs(qd[static_cast<std::size_t>(driven_[k])]);
    if (qa > 0) T = std::max(T, std::numbers::pi * w / qa);
  }
  return T;
}

double Controller::ramp_rate(double t) noexcept {
  if (ramp_ == Ramp::none || ramp_T_ <= 0) {
    ramp_ = Ramp::none;
    return 1.0;
  }
  const double x = std::clamp((t - ramp_t0_) / ramp_T_, 0.0, 1.0);
  const double c = cosine_step(x);
  if (ramp_ == Ramp::speeding) {
    if (x >= 1.0) ramp_ = Ramp::none;
    return c;
  }
  return 1.0 - c;
}

bool Controller::pause_ramp(bool wanted, double t, double dt, double& rate) noexcept {
  // A pause wanted starts the slowing (none needed at rest); one no longer wanted while
  // slowing turns it into speeding up from the rate it had reached.
  if (wanted && ramp_ != Ramp::slowing) {
    const double r0 = ramp_rate(t);
    ramp_T_ = ramp_need_s_;
    if (ramp_T_ < 2 * dt) {
      enter_pause(t);
      return true;
    }
    ramp_ = Ramp::slowing;
    ramp_t0_ = t - ramp_T_ * std::acos(std::clamp(2 * r0 - 1, -1.0, 1.0)) / std::numbers::pi;
  } else if (!wanted && ramp_ == Ramp::slowing) {
    const double r0 = ramp_rate(t);
    ramp_ = Ramp::speeding;
    ramp_t0_ = t - ramp_T_ * std::acos(std::clamp(1 - 2 * r0, -1.0, 1.0)) / std::numbers::pi;
  }
  const bool slowing = ramp_ == Ramp::slowing;
  rate = ramp_rate(t);
  if (slowing && rate <= 0) {
    enter_pause(t);
    return true;
  }
  // The path time lost to the ramp this cycle: the path's clock runs at the rate.
  const double lost = (1.0 - rate) * dt;
  t_approach_end_ += lost;
  t_draw_end_ += lost;
  t_return_end_ += lost;
  paused_s_ += lost;
  return false;
}

void Controller::enter_pause(double t) noexcept {
  // Where the pen is now: the last reference, at the path time it was sampled at.
  phase_ = Phase::pause;
  ramp_ = Ramp::none;
  pause_tp_ = tp_last_;
  pause_from_ = ref_table_;
  pause_dz_ = std::max(0.0, clear_z() - pause_from_.z());
  pause_T_ = lift_time(pause_dz_);
  pause_lifts_ = pause_dz_ > 1e-9;
  pause_stage_ = pause_lifts_ ? PauseStage::lifting : PauseStage::holding;
  pause_t0_ = pause_began_ = t;
  ++pauses_;
}

void Controller::joint_move(const Joints& q0, const Joints& q1, double T, double tau, Joints& q,
                            Joints& qd) const noexcept {
  const double x = std::clamp(tau / T, 0.0, 1.0);
  const double s = cosine_step(x);
  const double ds = x >= 1.0 ? 0.0 : 0.5 * std::numbers::pi * std::sin(std::numbers::pi * x) / T;
  for (std::size_t i = 0; i < n_; ++i) {
    q[i] = q0[i] + (q1[i] - q0[i]) * s;
    qd[i] = (q1[i] - q0[i]) * ds;
  }
}

Result<> Controller::start(const hal::JointState& s) {
  for (std::size_t i = 0; i < n_; ++i) {
    if (!std::isfinite(s.position_rad[i])) {
      return fail("the first measurement of " + m_.joints[i].name + " is not a number");
    }
    q_home_[i] = s.position_rad[i];
    pid_[i].reset();
  }
  DrivenJoints d;
  DrivenJoints seed;
  for (std::size_t k = 0; k < 3; ++k)
    seed[static_cast<int>(k)] = q_home_[static_cast<std::size_t>(driven_[k])];
  IkStatus st = table_ik(g_, path_.start_m(), seed, d);
  if (st != IkStatus::ok) {
    return fail("the path's start (above the first stroke) has no IK solution: " +
                std::string(kinematics::message(st)));
  }
  expand(d, q_start_);
  seed_ = d;
  st = table_ik(g_, path_.end_m(), d, d);
  if (st != IkStatus::ok) {
    return fail("the path's end has no IK solution: " + std::string(kinematics::message(st)));
  }
  expand(d, q_end_);
  t_approach_end_ = plan_approach();
  appr_t0_ = 0;
  t_draw_end_ = t_approach_end_ + path_.duration_s();
  t_return_end_ = t_draw_end_ + (m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
  phase_ = Phase::approach;
  reason_ = StopReason::none;
  stopping_for_ = StopReason::none;
  fault_joint_ = -1;
  supervisor_.reset();
  ref_ = q_home_;
  ref_rate_ = {};
  ref_table_ = table_of(q_home_);
  anchored_ = false;
  tp_last_ = 0;
  seg_last_ = -1;
  path_done_ = false;
  paused_s_ = 0;
  pauses_ = 0;
  ramp_ = Ramp::none;
  ramp_need_s_ = 0;
  stalled_ns_ = 0;
  probe_i_ = probe_done_ = 0;
  probe_missed_ = false;
  probe_.count = std::min(probe_.count, kMaxProbePoints);
  return ok();
}

bool Controller::begin_stop(StopReason r, int joint, double t) noexcept {
  if (phase_ == Phase::finished) return false;
  if (phase_ == Phase::stop_lift || phase_ == Phase::stop_hold || phase_ == Phase::rest) {
    // Already stopping: another stop request or the overrun bucket changes nothing, nor does
    // the fault that started this stop, still present. A new fault (another check, or the same
    // check on another joint) escalates to limp at once: the stop's own motion is no longer
    // trusted (a stuck encoder must not be driven for another stop_lift_s + stop_hold_s).
    if (r == StopReason::signal || r == StopReason::overrun) return false;
    if (r == reason_ && joint == fault_joint_) return false;
    if (reason_ != StopReason::done) stopping_for_ = reason_;
    reason_ = r;
    fault_joint_ = joint;
    return true;
  }
  reason_ = r;
  fault_joint_ = joint;
  stop_t0_ = t;
  stop_from_ = ref_table_;
  // Over the paper (drawing, paused, touching off) the pen goes up to one lift above it from
  // wherever it is: on the paper, in a hop (a short one stays low), in a pause's lift or
  // landing, in a touch-off's descent or retract. The joint-space moves (approach, return,
  // rest) keep the set-up's own way off the table.
  const bool over_paper = phase_ == Phase::draw || phase_ == Phase::pause || phase_ == Phase::probe;
  stop_dz_ = over_paper ? std::max(0.0, clear_z() - stop_from_.z()) : 0.0;
  stop_T_ = lift_time(stop_dz_);
  stop_lifts_ = stop_dz_ > 1e-9;
  ramp_ = Ramp::none;
  phase_ = stop_lifts_ ? Phase::stop_lift : Phase::stop_hold;
  return false;
}

bool Controller::finish(StopReason r, int joint, hal::JointCommand& cmd) noexcept {
  if (reason_ == StopReason::none || reason_ == StopReason::done) reason_ = r;
  if (fault_joint_ < 0) fault_joint_ = joint;
  phase_ = Phase::finished;
  // Effort backends: no effort until the caller deactivates. Position backends (NAO): held at
  // the reference at the joint's stiffness, which the backend's deactivate() ramps to 0; a
  // sudden 0 here would drop the arm before that ramp could start.
  cmd = hal::JointCommand{};
  for (std::size_t i = 0; i < n_; ++i) {
    cmd.position_rad[i] = ref_[i];
    if (interface_ == hal::CommandInterface::position) cmd.stiffness[i] = m_.joints[i].stiffness;
  }
  return false;
}

bool Controller::step(const CycleInput& in, const hal::JointState& s, hal::JointCommand& cmd,
                      LogRecord& rec) noexcept SKETCHBOT_NONBLOCKING {
  const bool more = cycle(in, s, cmd, rec);
  if (!more) {  // cycle() returns false exactly when it finished
    // The finishing cycle's log row says so, with what was commanded: held at the reference
    // (position backends) or no effort (effort backends).
    rec.phase = Phase::finished;
    rec.stroke = -1;
    rec.pen_down = 0;
    bool finite = true;
    for (std::size_t i = 0; i < n_; ++i) {
      rec.q_ref[i] = ref_[i];
      rec.effort[i] = 0;
      finite = finite && std::isfinite(rec.q[i]);
    }
    const Vector3d pm = finite ? table_of(rec.q) : ref_table_;
    for (int k = 0; k < 3; ++k) {
      rec.p_ref_m[static_cast<std::size_t>(k)] = ref_table_[k];
      rec.p_meas_m[static_cast<std::size_t>(k)] = pm[k];
    }
  }
  return more;
}

// The first cycle starts the approach where the arm is now.
void Controller::anchor(double t, const hal::JointState& s) noexcept {
  anchored_ = true;
  for (std::size_t i = 0; i < n_; ++i) q_home_[i] = ref_[i] = s.position_rad[i];
  const double draw_s = t_draw_end_ - t_approach_end_;
  const double return_s = t_return_end_ - t_draw_end_;
  appr_t0_ = t;
  t_approach_end_ = t + plan_approach();
  t_draw_end_ = t_approach_end_ + draw_s;
  t_return_end_ = t_draw_end_ +
                  std::max(return_s, m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
}

// approach: the legs from where the arm started, by time; then the drawing (or the touch-off).
void Controller::approach_ref(double t, Reference& r) noexcept {
  double t0 = appr_t0_;
  std::size_t k = 0;
  while (k + 1 < appr_count_ && t >= t0 + appr_T_[k]) t0 += appr_T_[k++];
  joint_move(k == 0 ? q_home_ : appr_[k - 1], appr_[k], appr_T_[k], t - t0, r.q, r.qd);
  ref_table_ = table_of(r.q);
  if (t < t_approach_end_) return;
  phase_ = Phase::draw;
  if (probe_.count > 0) {
    phase_ = Phase::probe;
    probe_stage_ = ProbeStage::descend;
    probe_t0_ = t;
    probe_hits_ = 0;
    ph_n_ = 0;
    probe_from_ = ref_table_;
  }
}

// draw: the timed path through the IK, its joint rates by a central difference; the pause's
// ramp slows it to rest (then the pause proper holds it there).
void Controller::draw_ref(const CycleInput& in, Reference& r) noexcept {
  const double t = in.t_s, dt = in.dt_s;
  double rate = 1.0;
  if (pause_ramp(in.pause_requested, t, dt, rate)) {  // at rest on the path: the pause
    r.q = ref_;
    return;
  }
  const double tp = t - t_approach_end_;
  const double h = dt / 2;
  // Sampled in increasing time, so the path's cursor only moves forward.
  const Vector3d p_minus = path_.sample(std::max(0.0, tp - h)).p_m;
  const PathSample ps = path_.sample(tp);
  const Vector3d p_plus = path_.sample(tp + h).p_m;
  DrivenJoints d, d_minus, d_plus;
  if (table_ik(g_, ps.p_m, seed_, d) != IkStatus::ok ||
      table_ik(g_, p_minus, d, d_minus) != IkStatus::ok ||
      table_ik(g_, p_plus, d, d_plus) != IkStatus::ok) {
    begin_stop(StopReason::ik_failure, -1, t);
    r.q = ref_;
    return;
  }
  seed_ = d;
  expand(d, r.q);
  tp_last_ = tp;
  seg_last_ = ps.segment;
  stroke_last_ = ps.stroke;
  path_done_ = ps.done;
  Joints q_minus{}, q_plus{};
  expand(d_minus, q_minus);
  expand(d_plus, q_plus);
  const double span = (tp + h) - std::max(0.0, tp - h);
  for (std::size_t i = 0; i < n_; ++i) r.qd[i] = (q_plus[i] - q_minus[i]) / span;
  ramp_need_s_ = ramp_time(ps.pen_down, ps.v_m_s.norm(), r.qd);
  for (std::size_t i = 0; i < n_; ++i) r.qd[i] *= rate;
  if (ps.done) {
    phase_ = Phase::ret;
    ramp_ = Ramp::none;
    for (std::size_t i = 0; i < n_; ++i) r.qd[i] = 0;
  }
  ref_table_ = ps.p_m;
  r.stroke = ps.stroke;
  r.pen_down = ps.pen_down;
}

// pause: lift where the pen came to rest, hold until the pause is let go, lower there, and go
// on along the path from the time it paused at.
void Controller::pause_ref(const CycleInput& in, Reference& r) noexcept {
  const double t = in.t_s, dt = in.dt_s;
  const double x = pause_T_ > 0 ? std::clamp((t - pause_t0_) / pause_T_, 0.0, 1.0) : 1.0;
  const double c = cosine_step(x);
  double up = 0;  // the pen's height above where it paused, as a share of pause_dz_
  switch (pause_stage_) {
    case PauseStage::lifting:
      up = c;
      if (x >= 1.0) pause_stage_ = PauseStage::holding;
      break;
    case PauseStage::holding:
      up = pause_lifts_ ? 1.0 : 0.0;
      if (!in.pause_requested) {
        pause_t0_ = t;
        pause_stage_ = pause_lifts_ ? PauseStage::lowering : PauseStage::holding;
        if (!pause_lifts_) up = -1;  // nothing to lower: go on now
      }
      break;
    case PauseStage::lowering:
      up = 1.0 - c;
      if (x >= 1.0) up = -1;  // down where it paused: go on
      break;
  }
  if (up < 0) {
    // Go on: the path resumes at the time it paused at, from the next cycle.
    const double shift = (t - pause_tp_) - t_approach_end_;
    t_approach_end_ += shift;
    t_draw_end_ += shift;
    t_return_end_ += shift;
    paused_s_ += t - pause_began_;
    phase_ = Phase::draw;
    // Speeding up along the path again, by the ramp that slowed it (none if it paused at
    // rest).
    ramp_ = ramp_T_ >= 2 * dt ? Ramp::speeding : Ramp::none;
    ramp_t0_ = t;
    up = 0;
  }
  // Where it paused (or cannot lift here): hold.
  if (up == 0 || !reach(pause_from_ + Vector3d(0, 0, pause_dz_ * up), r.q)) r.q = ref_;
  if (up == 0) ref_table_ = pause_from_;
  r.stroke = stroke_last_;  // the log and the progress line keep the stroke it paused in
}

// ret, stop_lift, stop_hold, rest: the ways the run ends. True when it finishes this cycle.
bool Controller::ending_ref(double t, Reference& r) noexcept {
  switch (phase_) {
    case Phase::ret:
      if (m_.has_rest) {  // the drawing ends at the rest pose, by its waypoints
        begin_rest(t);
        r.q = ref_;
        return false;
      }
      joint_move(q_end_, q_home_, t_return_end_ - t_draw_end_, t - t_draw_end_, r.q, r.qd);
      ref_table_ = table_of(r.q);
      if (t >= t_return_end_) {
        reason_ = StopReason::done;
        phase_ = Phase::stop_hold;
        stop_t0_ = t;
      }
      return false;
    case Phase::stop_lift: {
      const double x = std::clamp((t - stop_t0_) / stop_T_, 0.0, 1.0);
      const double c = cosine_step(x);
      if (!reach(stop_from_ + Vector3d(0, 0, stop_dz_ * c), r.q)) r.q = ref_;  // cannot lift
      if (x >= 1.0) {
        phase_ = Phase::stop_hold;
        stop_t0_ = t;
      }
      return false;
    }
    case Phase::stop_hold: {
      r.q = ref_;
      const double hold = reason_ == StopReason::done ? 0.2 : m_.stop_hold_s;
      if (t - stop_t0_ < hold) return false;
      if (!m_.has_rest || reason_ == StopReason::done) return true;
      begin_rest(t);  // a stop ends at the rest pose too
      return false;
    }
    case Phase::rest:
      joint_move(leg_from_, legs_[leg_], leg_T_, t - leg_t0_, r.q, r.qd);
      ref_table_ = table_of(r.q);
      if (t - leg_t0_ < leg_T_) return false;
      if (leg_ + 1 >= leg_count_) {
        if (reason_ == StopReason::none) reason_ = StopReason::done;
        return true;
      }
      leg_from_ = legs_[leg_];
      ++leg_;
      leg_t0_ = t;
      leg_T_ = move_time(leg_from_, legs_[leg_]);
      return false;
    default:
      return false;
  }
}

// Per-joint PID on the reference, and the command the interface takes; false (the joint in
// `bad`) when a command is not finite.
bool Controller::command(const Reference& r, const hal::JointState& s, double dt,
                         hal::JointCommand& cmd, LogRecord& rec, int& bad) noexcept {
  cmd = hal::JointCommand{};
  for (std::size_t i = 0; i < n_; ++i) {
    const ControlledJoint& j = m_.joints[i];
    const double e = r.q[i] - s.position_rad[i];
    const double e_dot = r.qd[i] - s.velocity_rad_s[i];
    const double u = pid_[i].update(e, e_dot, dt);
    if (interface_ == hal::CommandInterface::effort) {
      cmd.position_rad[i] = r.q[i];
      cmd.velocity_rad_s[i] = r.qd[i];
      cmd.kp[i] = j.impedance_kp;
      cmd.kd[i] = j.impedance_kd;
      cmd.effort_nm[i] = u;
    } else {
      cmd.position_rad[i] = r.q[i] + u;
      cmd.velocity_rad_s[i] = r.qd[i];
      cmd.stiffness[i] = j.stiffness;
    }
    if (!std::isfinite(cmd.position_rad[i]) || !std::isfinite(cmd.effort_nm[i])) {
      bad = static_cast<int>(i);
      return false;
    }
    rec.q_ref[i] = r.q[i];
    rec.effort[i] = u;
  }
  return true;
}

bool Controller::cycle(const CycleInput& in, const hal::JointState& s, hal::JointCommand& cmd,
                       LogRecord& rec) noexcept {
  const double t = in.t_s, dt = in.dt_s;
  rec.t_s = t;
  rec.hot_joint = s.hottest_joint;
  rec.hot_status = s.hottest_status;
  rec.hot_c = std::isfinite(s.hottest_c) ? s.hottest_c : 0.0;
  rec.status = in.status == hal::Status::ok         ? motion::LinkStatus::ok
               : in.status == hal::Status::degraded ? motion::LinkStatus::degraded
                                                    : motion::LinkStatus::fault;
  for (std::size_t i = 0; i < n_; ++i) rec.q[i] = s.position_rad[i];
  if (phase_ == Phase::finished) return finish(reason_, fault_joint_, cmd);

  // The supervisor: faults the controller cannot act through first.
  if (const Finding f = supervisor_.check_feedback(s, in.status, in.now_ns); f.failed()) {
    return finish(f.reason, f.joint, cmd);
  }
  if (!anchored_) anchor(t, s);
  if (const Finding f = supervisor_.check_motion(s, ref_); f.failed()) {
    if (begin_stop(f.reason, f.joint, t)) return finish(reason_, fault_joint_, cmd);
  }
  if (in.stalled_ns > 0 && stalled_ns_ == 0 && phase_ != Phase::finished)
    stalled_ns_ = in.stalled_ns;
  if (in.overrun_fault) begin_stop(StopReason::overrun, -1, t);
  if (in.stop_requested) begin_stop(StopReason::signal, -1, t);

  // The phase: this cycle's reference.
  Reference r;
  switch (phase_) {
    case Phase::approach:
      approach_ref(t, r);
      break;
    case Phase::probe:
      probe_cycle(t, rec.q, r.q, r.qd);
      if (dt > 0 && phase_ == Phase::probe) {
        for (std::size_t i = 0; i < n_; ++i) r.qd[i] = (r.q[i] - ref_[i]) / dt;
      }
      break;
    case Phase::draw:
      draw_ref(in, r);
      break;
    case Phase::pause:
      pause_ref(in, r);
      break;
    default:
      if (ending_ref(t, r)) return finish(reason_, fault_joint_, cmd);
      break;
  }
  ref_ = r.q;
  ref_rate_ = r.qd;
  ref_pen_down_ = r.pen_down && (phase_ == Phase::draw);

  // The PID and the command, then the log row.
  int bad = -1;
  if (!command(r, s, dt, cmd, rec, bad)) return finish(StopReason::non_finite, bad, cmd);
  rec.stroke = r.stroke >= 0 ? r.stroke + stroke_base_ : r.stroke;
  rec.pen_down = ref_pen_down_ ? 1 : 0;
  rec.phase = phase_;
  const Vector3d pm = table_of(rec.q);
  for (int k = 0; k < 3; ++k) {
    rec.p_ref_m[static_cast<std::size_t>(k)] = ref_table_[k];
    rec.p_meas_m[static_cast<std::size_t>(k)] = pm[k];
  }
  return true;
}

void Controller::begin_probe_move(ProbeStage stage, const Vector3d& to, double speed,
                                  double t) noexcept {
  probe_stage_ = stage;
  probe_from_ = ref_table_;
  probe_to_ = to;
  probe_t0_ = t;
  // A cosine profile peaks at π/2 times the mean speed.
  probe_T_ = std::max(0.3, std::numbers::pi / 2 * (to - ref_table_).norm() / speed);
}

double Controller::probe_mean_lag(double t0, double t1) const noexcept {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < std::min(ph_n_, kProbeHistory); ++k) {
    if (ph_t_[k] >= t0 && ph_t_[k] <= t1) {
      sum += ph_lag_[k];
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

bool Controller::probe_line(double t0, double t1, double& a, double& b) const noexcept {
  double n = 0, st = 0, sz = 0, stt = 0, stz = 0;
  for (std::size_t k = 0; k < std::min(ph_n_, kProbeHistory); ++k) {
    if (ph_t_[k] < t0 || ph_t_[k] > t1) continue;
    n += 1;
    st += ph_t_[k];
    sz += ph_z_[k];
    stt += ph_t_[k] * ph_t_[k];
    stz += ph_t_[k] * ph_z_[k];
  }
  const double den = n * stt - st * st;
  if (n < 3 || std::abs(den) < 1e-12) return false;
  b = (n * stz - st * sz) / den;
  a = (sz - b * st) / n;
  return true;
}

void Controller::probe_cycle(double t, const Joints& measured, Joints& q, Joints& qd) noexcept {
  const double top_z = g_.drawing_height_m + g_.lift_m;
  const std::size_t i = probe_i_;
  const Vector3d top(probe_.xy_m[i][0], probe_.xy_m[i][1], top_z);
  Vector3d p = ref_table_;
  qd = {};
  switch (probe_stage_) {
    case ProbeStage::descend: {
      const double tau = t - probe_t0_;
      p = top - Vector3d(0, 0, probe_.speed_m_s * tau);
      // The measurement answers the last cycle's reference: how far the tip stays above it.
      const double z_meas = table_of(measured).z();
      const std::size_t slot = ph_n_++ % kProbeHistory;
      ph_t_[slot] = tau;
      ph_lag_[slot] = z_meas - ref_table_.z();
      ph_z_[slot] = z_meas;
      constexpr double kFreeFrom = kProbeFreeAirS, kFreeTo = 0.8, kNow = 0.1, kPress = 0.3;
      ProbeResult& r = probe_results_[i];
      const double base = probe_mean_lag(tau - kFreeFrom, tau - kFreeTo);
      if (tau >= kFreeFrom) {
        probe_hits_ =
            probe_mean_lag(tau - kNow, tau) - base > probe_.threshold_m ? probe_hits_ + 1 : 0;
        if (probe_hits_ >= 3) {
          // Where the free-air line meets the pressing one; the last measurement if they are
          // parallel (no slope change seen).
          double a1 = 0, b1 = 0, a2 = 0, b2 = 0, z = z_meas;
          if (probe_line(tau - kFreeFrom, tau - kFreeTo, a1, b1) &&
              probe_line(tau - kPress, tau, a2, b2) && std::abs(b1 - b2) > 1e-6) {
            const double tc = (a2 - a1) / (b1 - b2);
            if (tc > tau - kFreeFrom && tc < tau) z = a1 + b1 * tc;
          }
          r = {top.x(), top.y(), true, z, base};
          probe_done_ = i + 1;
          begin_probe_move(ProbeStage::retract, top, probe_.travel_m_s / 2, t);
          p = ref_table_;  // hold this cycle
          break;
        }
      }
      if (p.z() < g_.drawing_height_m - probe_.below_m) {
        r = {top.x(), top.y(), false, p.z(), base};
        probe_done_ = i + 1;
        probe_missed_ = true;
        begin_probe_move(ProbeStage::retract, top, probe_.travel_m_s / 2, t);
        p = ref_table_;
      }
      break;
    }
    case ProbeStage::retract:
    case ProbeStage::travel: {
      const double x = std::clamp((t - probe_t0_) / probe_T_, 0.0, 1.0);
      p = probe_from_ + (probe_to_ - probe_from_) * cosine_step(x);
      if (x < 1.0) break;
      if (probe_stage_ == ProbeStage::travel) {  // above the next point: down
        probe_stage_ = ProbeStage::descend;
        probe_t0_ = t;
        probe_hits_ = 0;
        ph_n_ = 0;
      } else if (probe_missed_) {
        begin_stop(StopReason::no_contact, -1, t);
      } else if (i + 1 < probe_.count) {
        probe_i_ = i + 1;
        begin_probe_move(ProbeStage::travel,
                         Vector3d(probe_.xy_m[i + 1][0], probe_.xy_m[i + 1][1], top_z),
                         probe_.travel_m_s, t);
      } else {  // every point done: back as after a drawing
        phase_ = Phase::ret;
        t_draw_end_ = t;
        t_return_end_ = t + (m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
      }
      break;
    }
  }
  if (!reach(p, q)) {
    begin_stop(StopReason::ik_failure, -1, t);
    q = ref_;
  }
}

bool Controller::reach(const Vector3d& p, Joints& q) noexcept {
  DrivenJoints d;
  if (table_ik(g_, p, seed_, d) != IkStatus::ok) return false;
  seed_ = d;
  expand(d, q);
  ref_table_ = p;
  return true;
}

Progress Controller::progress() const noexcept {
  Progress p;
  p.paused_s = paused_s_;
  p.pauses = pauses_;
  if (path_done_) {
    p.completed = stroke_base_ + path_.stroke_count();
    p.finished = true;
    return p;
  }
  p.completed = stroke_base_;
  if (seg_last_ < 0 || static_cast<std::size_t>(seg_last_) >= path_.segments().size()) return p;
  const motion::Segment& seg = path_.segments()[static_cast<std::size_t>(seg_last_)];
  switch (seg.kind) {
    case motion::SegmentKind::draw: {
      p.completed += seg.stroke;
      p.in_stroke = true;
      p.point = seg.point;
      const Vector3d at = path_.sample(tp_last_).p_m;
      p.x_m = at.x();
      p.y_m = at.y();
      break;
    }
    case motion::SegmentKind::lift:
      p.completed += seg.stroke + 1;
      break;
    case motion::SegmentKind::travel:
    case motion::SegmentKind::lower:
      p.completed += seg.stroke;
      break;
  }
  return p;
}

std::string Controller::describe() const {
  std::string s = to_string(reason_);
  if (fault_joint_ >= 0 && static_cast<std::size_t>(fault_joint_) < n_) {
    s += " (" + m_.joints[static_cast<std::size_t>(fault_joint_)].name + ")";
  }
  if (supervisor_.stale_age_ns() >= 0) {
    char b[96];
    std::snprintf(b, sizeof b, ": the measurement was %.1f ms old (at most %.1f ms)",
                  static_cast<double>(supervisor_.stale_age_ns()) * 1e-6,
                  static_cast<double>(m_.supervisor.max_feedback_age_ns) * 1e-6);
    s += b;
  }
  if (reason_ == StopReason::overrun && stalled_ns_ > 0) {
    char b[128];
    std::snprintf(b, sizeof b,
                  ": the loop froze for %.0f ms (the process stopped or starved: SIGSTOP, a "
                  "debugger, load)",
                  static_cast<double>(stalled_ns_) * 1e-6);
    s += b;
  }
  if (stopping_for_ != StopReason::none) {
    s += std::string(" during the controlled stop for ") + to_string(stopping_for_) +
         ", so it went limp at once";
  }
  return s;
}

}  // namespace sketchbot::rt
