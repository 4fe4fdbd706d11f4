// The controller's cycle: the supervisor, the phases' references, the PID and the command
// (controller.hpp). Everything here runs once per cycle: no allocation, no locks, no printing.
#include <algorithm>
#include <cmath>

#include "controller_detail.hpp"
#include "sketchbot/kinematics/fk.hpp"

namespace sketchbot::rt {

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
inline void Controller::anchor(double t, const hal::JointState& s) noexcept {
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
inline void Controller::approach_ref(double t, Reference& r) noexcept {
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
inline void Controller::draw_ref(const CycleInput& in, Reference& r) noexcept {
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
inline void Controller::pause_ref(const CycleInput& in, Reference& r) noexcept {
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
inline bool Controller::ending_ref(double t, Reference& r) noexcept {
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
inline bool Controller::command(const Reference& r, const hal::JointState& s, double dt,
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

bool Controller::reach(const Vector3d& p, Joints& q) noexcept {
  DrivenJoints d;
  if (table_ik(g_, p, seed_, d) != IkStatus::ok) return false;
  seed_ = d;
  expand(d, q);
  ref_table_ = p;
  return true;
}

}  // namespace sketchbot::rt
