// The controller's cycle: the supervisor, the phases' references, the PID and the command
// (controller.hpp). Everything here runs once per cycle: no allocation, no locks, no printing.
#include <algorithm>
#include <cmath>

#include "controller_phases.hpp"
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

bool Controller::finish(StopReason r, int joint, hal::JointCommand& cmd) noexcept {
  if (reason_ == StopReason::none || reason_ == StopReason::done) reason_ = r;
  if (fault_joint_ < 0) fault_joint_ = joint;
  phase_ = Finished{};
  has_next_ = false;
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

// The first cycle starts the approach where the arm is now (it is the approach's first cycle).
inline void Controller::anchor(double t, const hal::JointState& s) noexcept {
  anchored_ = true;
  for (std::size_t i = 0; i < n_; ++i) q_home_[i] = ref_[i] = s.position_rad[i];
  const double draw_s = t_draw_end_ - t_approach_end_;
  const double return_s = t_return_end_ - t_draw_end_;
  double approach_s = 0;
  if (auto* a = std::get_if<Approach>(&phase_)) {
    a->t0 = t;
    approach_s = plan_approach(*a);
  }
  t_approach_end_ = t + approach_s;
  t_draw_end_ = t_approach_end_ + draw_s;
  t_return_end_ = t_draw_end_ +
                  std::max(return_s, m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
}

// Per-joint PID on the reference, and the command the interface takes; false (the joint in
// `bad`) when a command is not finite.
inline bool Controller::command(const Reference& r, const hal::JointState& s, double dt,
                                hal::JointCommand& cmd, LogRecord& rec, int& bad) noexcept {
  cmd = hal::JointCommand{};
  const config::FeedforwardConfig& ff = m_.feedforward;
  const double lead = ff.lead_s;
  for (std::size_t i = 0; i < n_; ++i) {
    const ControlledJoint& j = m_.joints[i];
    const double e = r.q[i] - s.position_rad[i];
    const double e_dot = r.qd[i] - s.velocity_rad_s[i];
    // The reference `lead` ahead, carried on by its rates: what the joint should be doing
    // when this command acts.
    const double q_c = r.q[i] + (r.qd[i] + 0.5 * r.qdd[i] * lead) * lead;
    const double qd_c = r.qd[i] + r.qdd[i] * lead;
    const bool effort = interface_ == hal::CommandInterface::effort;
    // The joint model's torque for the reference: effort backends add it before the PID's
    // clamp; a position backend with a torque offset (CiA 402 CSP) is given it apart.
    const config::JointConfig::Model& jm = j.model;
    const double coulomb = jm.coulomb_nm * std::clamp(qd_c / ff.coulomb_blend_rad_s, -1.0, 1.0);
    const double tau_ff = ff.inertia * jm.inertia_kg_m2 * r.qdd[i] +
                          ff.friction * (jm.viscous_nm_s_rad * qd_c + coulomb) +
                          ff.gravity * jm.gravity_nm * std::sin(q_c - jm.gravity_zero_rad);
    cmd.model_nm[i] = tau_ff;
    const double u = pid_[i].update(e, e_dot, dt, effort ? tau_ff : 0.0);
    cmd.velocity_rad_s[i] = qd_c;
    if (effort) {
      cmd.position_rad[i] = q_c;
      cmd.kp[i] = j.impedance_kp;
      cmd.kd[i] = j.impedance_kd;
      cmd.effort_nm[i] = u;
    } else {
      cmd.position_rad[i] = q_c + u;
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
  if (std::holds_alternative<Finished>(phase_)) return finish(reason_, fault_joint_, cmd);

  // The supervisor: faults the controller cannot act through first.
  if (const Finding f = supervisor_.check_feedback(s, in.status, in.now_ns); f.failed()) {
    return finish(f.reason, f.joint, cmd);
  }
  if (!anchored_) anchor(t, s);
  if (const Finding f = supervisor_.check_motion(s, ref_); f.failed()) {
    if (begin_stop(f.reason, f.joint, t)) return finish(reason_, fault_joint_, cmd);
  }
  if (in.stalled_ns > 0 && stalled_ns_ == 0) stalled_ns_ = in.stalled_ns;
  if (in.overrun_fault) begin_stop(StopReason::overrun, -1, t);
  if (in.stop_requested) begin_stop(StopReason::signal, -1, t);
  if (in.button_stop) begin_stop(StopReason::button, -1, t);
  take_next();  // a stop starts this cycle

  // The phase: this cycle's reference, and the phase it names next.
  Reference r;
  std::visit([&](auto& p) { p.reference(*this, in, rec.q, r); }, phase_);
  take_next();
  if (std::holds_alternative<Finished>(phase_)) return finish(reason_, fault_joint_, cmd);
  ref_ = r.q;
  ref_pen_down_ = r.pen_down && std::holds_alternative<Draw>(phase_);

  // The PID and the command, then the log row.
  int bad = -1;
  if (!command(r, s, dt, cmd, rec, bad)) return finish(StopReason::non_finite, bad, cmd);
  rec.stroke = r.stroke >= 0 ? r.stroke + stroke_base_ : r.stroke;
  rec.pen_down = ref_pen_down_ ? 1 : 0;
  rec.phase = kind(phase_);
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
                            Joints& qd, Joints& qdd) const noexcept {
  const double x = std::clamp(tau / T, 0.0, 1.0);
  const double s = cosine_step(x);
  const bool moving = x < 1.0 && T > 0;
  const double pi = std::numbers::pi;
  const double ds = moving ? 0.5 * pi * std::sin(pi * x) / T : 0.0;
  const double dds = moving ? 0.5 * pi * pi * std::cos(pi * x) / (T * T) : 0.0;
  for (std::size_t i = 0; i < n_; ++i) {
    q[i] = q0[i] + (q1[i] - q0[i]) * s;
    qd[i] = (q1[i] - q0[i]) * ds;
    qdd[i] = (q1[i] - q0[i]) * dds;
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
