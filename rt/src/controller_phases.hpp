// The controller's phases (controller.hpp), one cycle each: the reference, and the next phase
// when this one is done. Included by controller_cycle.cpp only, so that the cycle's dispatch
// inlines them; the touch-off's cycle is in controller_probe.cpp. Everything here runs once
// per cycle: no allocation, no locks, no printing.
#pragma once

#include <algorithm>
#include <cmath>

#include "controller_detail.hpp"

namespace sketchbot::rt {

// approach: the legs from where the arm started, by time; then the drawing (or the touch-off).
inline void Controller::Approach::reference(Controller& c, const CycleInput& in, const Joints&,
                                            Reference& r) noexcept {
  const double t = in.t_s;
  double at = t0;
  std::size_t k = 0;
  while (k + 1 < count && t >= at + T[k]) at += T[k++];
  c.joint_move(k == 0 ? c.q_home_ : legs[k - 1], legs[k], T[k], t - at, r.q, r.qd, r.qdd);
  c.ref_table_ = c.table_of(r.q);
  if (t < c.t_approach_end_) return;
  if (c.probe_.count == 0) {
    c.next(Draw{});
    return;
  }
  Probe p;
  p.t0 = t;
  p.from = c.ref_table_;
  c.ph_n_ = 0;
  c.next(p);
}

inline double Controller::Draw::rate(double t) noexcept {
  if (ramp == Ramp::none || T <= 0) {
    ramp = Ramp::none;
    return 1.0;
  }
  const double x = std::clamp((t - t0) / T, 0.0, 1.0);
  const double s = cosine_step(x);
  if (ramp == Ramp::speeding) {
    if (x >= 1.0) ramp = Ramp::none;
    return s;
  }
  return 1.0 - s;
}

inline bool Controller::Draw::ramp_step(Controller& c, bool wanted, double t, double dt,
                                        double& r) noexcept {
  // Where the pen is now (the last reference, at the path time it was sampled at) is where
  // the pause lifts it.
  const auto enter_pause = [&] {
    Pause p;
    p.draw = *this;
    p.draw.ramp = Ramp::none;
    p.tp = c.tp_last_;
    p.from = c.ref_table_;
    p.dz = std::max(0.0, c.clear_z() - p.from.z());
    p.T = c.lift_time(p.dz);
    p.lifts = p.dz > 1e-9;
    p.stage = p.lifts ? Pause::Stage::lifting : Pause::Stage::holding;
    p.t0 = p.began = t;
    ++c.pauses_;
    c.next(p);
  };
  // A pause wanted starts the slowing (none needed at rest); one no longer wanted while
  // slowing turns it into speeding up from the rate it had reached.
  if (wanted && ramp != Ramp::slowing) {
    const double r0 = rate(t);
    T = need_s;
    if (T < 2 * dt) {
      enter_pause();
      return true;
    }
    ramp = Ramp::slowing;
    t0 = t - T * std::acos(std::clamp(2 * r0 - 1, -1.0, 1.0)) / std::numbers::pi;
  } else if (!wanted && ramp == Ramp::slowing) {
    const double r0 = rate(t);
    ramp = Ramp::speeding;
    t0 = t - T * std::acos(std::clamp(1 - 2 * r0, -1.0, 1.0)) / std::numbers::pi;
  }
  const bool slowing = ramp == Ramp::slowing;
  r = rate(t);
  if (slowing && r <= 0) {
    enter_pause();
    return true;
  }
  // The path time lost to the ramp this cycle: the path's clock runs at the rate.
  const double lost = (1.0 - r) * dt;
  c.t_approach_end_ += lost;
  c.t_draw_end_ += lost;
  c.t_return_end_ += lost;
  (after_change ? c.changed_s_ : c.paused_s_) += lost;
  return false;
}

// draw: the timed path through the IK, its joint rates by a central difference; the pause's
// ramp slows it to rest (then the pause proper holds it there).
inline void Controller::Draw::reference(Controller& c, const CycleInput& in, const Joints&,
                                        Reference& r) noexcept {
  const double t = in.t_s, dt = in.dt_s;
  double path_rate = 1.0;
  if (ramp_step(c, c.pause_wanted(in), t, dt, path_rate)) {  // at rest on the path: the pause
    r.q = c.ref_;
    return;
  }
  if (ramp == Ramp::none) after_change = false;
  double tp = t - c.t_approach_end_;
  // A stop for the operator: where the pen is at rest at the stroke's end (this cycle is at
  // most one cycle past it, where the path has barely moved), the change begins.
  const bool stops = c.next_stop_ < c.stop_count_ && tp >= c.stop_t_[c.next_stop_];
  if (stops) tp = c.stop_t_[c.next_stop_];
  const double h = dt / 2;
  // Sampled in increasing time, so the path's cursor only moves forward.
  const Vector3d p_minus = c.path_.sample(std::max(0.0, tp - h)).p_m;
  const PathSample ps = c.path_.sample(tp);
  const Vector3d p_plus = c.path_.sample(tp + h).p_m;
  DrivenJoints d, d_minus, d_plus;
  if (table_ik(c.g_, ps.p_m, c.seed_, d) != IkStatus::ok ||
      table_ik(c.g_, p_minus, d, d_minus) != IkStatus::ok ||
      table_ik(c.g_, p_plus, d, d_plus) != IkStatus::ok) {
    c.begin_stop(StopReason::ik_failure, -1, t);
    r.q = c.ref_;
    return;
  }
  c.seed_ = d;
  c.expand(d, r.q);
  c.tp_last_ = tp;
  c.seg_last_ = ps.segment;
  c.stroke_last_ = ps.stroke;
  c.path_done_ = ps.done;
  Joints q_minus{}, q_plus{};
  c.expand(d_minus, q_minus);
  c.expand(d_plus, q_plus);
  const double back = tp - std::max(0.0, tp - h), span = back + h;
  for (std::size_t i = 0; i < c.n_; ++i) {
    r.qd[i] = (q_plus[i] - q_minus[i]) / span;
    // The second difference over the same samples (unequal steps at the path's start).
    r.qdd[i] =
        back > 0 ? 2 * ((q_plus[i] - r.q[i]) / h - (r.q[i] - q_minus[i]) / back) / span : 0.0;
  }
  need_s = c.ramp_time(ps.pen_down, ps.v_m_s.norm(), r.qd);
  for (std::size_t i = 0; i < c.n_; ++i) {
    r.qd[i] *= path_rate;
    r.qdd[i] *= path_rate * path_rate;  // the ramp's own rate of change left out
  }
  if (ps.done) {
    c.next(Return{});
    for (std::size_t i = 0; i < c.n_; ++i) r.qd[i] = r.qdd[i] = 0;
  }
  if (stops) {
    Change ch;
    ch.stop = c.next_stop_++;
    ch.t0 = t;
    ch.from = ps.p_m;
    ch.dz = std::max(0.0, c.clear_z() + c.stop_rise_[ch.stop] - ps.p_m.z());
    ch.T = c.lift_time(ch.dz);
    c.seg_last_ = c.stop_seg_[ch.stop];      // the stroke is done: progress counts it whole
    c.pause_polarity_ = in.pause_requested;  // a pause wanted now is this stop's
    c.at_change_ = true;
    ++c.changes_;
    for (std::size_t i = 0; i < c.n_; ++i) r.qd[i] = r.qdd[i] = 0;
    c.next(ch);
  }
  c.ref_table_ = ps.p_m;
  r.stroke = ps.stroke;
  r.pen_down = ps.pen_down;
}

// pause: lift where the pen came to rest, hold until the pause is let go, lower there, and go
// on along the path from the time it paused at.
inline void Controller::Pause::reference(Controller& c, const CycleInput& in, const Joints&,
                                         Reference& r) noexcept {
  const double t = in.t_s, dt = in.dt_s;
  const double x = T > 0 ? std::clamp((t - t0) / T, 0.0, 1.0) : 1.0;
  const double s = cosine_step(x);
  double up = 0;  // the pen's height above where it paused, as a share of dz
  switch (stage) {
    case Stage::lifting:
      up = s;
      if (x >= 1.0) stage = Stage::holding;
      break;
    case Stage::holding:
      up = lifts ? 1.0 : 0.0;
      if (!c.pause_wanted(in)) {
        t0 = t;
        stage = lifts ? Stage::lowering : Stage::holding;
        if (!lifts) up = -1;  // nothing to lower: go on now
      }
      break;
    case Stage::lowering:
      up = 1.0 - s;
      if (x >= 1.0) up = -1;  // down where it paused: go on
      break;
  }
  if (up < 0) {
    // Go on: the path resumes at the time it paused at, from the next cycle.
    const double shift = (t - tp) - c.t_approach_end_;
    c.t_approach_end_ += shift;
    c.t_draw_end_ += shift;
    c.t_return_end_ += shift;
    c.paused_s_ += t - began;
    // Speeding up along the path again, by the ramp that slowed it (none if it paused at
    // rest).
    Draw d = draw;
    d.ramp = d.T >= 2 * dt ? Draw::Ramp::speeding : Draw::Ramp::none;
    d.t0 = t;
    c.next(d);
    up = 0;
  }
  // Where it paused (or cannot lift here): hold.
  if (up == 0 || !c.reach(from + Vector3d(0, 0, dz * up), r.q)) r.q = c.ref_;
  if (up == 0) c.ref_table_ = from;
  r.stroke = c.stroke_last_;  // the log and the progress line keep the stroke it paused in
}

inline bool Controller::Change::follow(Controller& c, double t, Reference& r) noexcept {
  c.joint_move(leg_from, legs[leg], T, t - t0, r.q, r.qd, r.qdd);
  c.ref_table_ = c.table_of(r.q);
  if (t - t0 < T) return false;
  if (leg + 1 >= count) return true;
  leg_from = legs[leg];
  ++leg;
  t0 = t;
  T = c.move_time(leg_from, legs[leg]);
  return false;
}

// change: up from the stroke's end, by the waypoints to the park pose, wait there for the
// operator, back by them to the top of the hop after the stroke, and on along the path from
// rest (the pause's speeding ramp).
inline void Controller::Change::reference(Controller& c, const CycleInput& in, const Joints&,
                                          Reference& r) noexcept {
  const double t = in.t_s;
  r.stroke = c.stroke_last_;
  switch (stage) {
    case Stage::lifting: {
      const double x = T > 0 ? std::clamp((t - t0) / T, 0.0, 1.0) : 1.0;
      if (!c.reach(from + Vector3d(0, 0, dz * cosine_step(x)), r.q)) r.q = c.ref_;
      if (x < 1.0) return;
      std::array<Joints, 5> to{};
      count = c.park_legs(r.q, to);
      for (std::size_t k = 0; k < count; ++k) legs[k] = to[k];
      leg = 0;
      leg_from = r.q;
      t0 = t;
      T = count > 0 ? c.move_time(leg_from, legs[0]) : 0.0;
      stage = count > 0 ? Stage::parking : Stage::waiting;  // no park pose: it waits here
      return;
    }
    case Stage::parking:
      if (follow(c, t, r)) stage = Stage::waiting;
      return;
    case Stage::waiting: {
      r.q = c.ref_;
      if (!c.pause_wanted(in)) return;
      c.pause_polarity_ = in.pause_requested;  // the operator went on
      // Back to the hop's top: its joints by IK from where the pen left the paper, the
      // waypoints backwards, and the speeding ramp's time there.
      const double tl = c.stop_top_t_[stop], h = in.dt_s / 2;
      DrivenJoints d, dm, dp;
      if (table_ik(c.g_, c.path_.sample(tl - h).p_m, c.seed_, dm) != IkStatus::ok ||
          table_ik(c.g_, c.path_.sample(tl).p_m, dm, d) != IkStatus::ok ||
          table_ik(c.g_, c.path_.sample(tl + h).p_m, d, dp) != IkStatus::ok) {
        c.begin_stop(StopReason::ik_failure, -1, t);
        return;
      }
      Joints q_top{}, qm{}, qp{}, qd{};
      c.expand(d, q_top);
      c.expand(dm, qm);
      c.expand(dp, qp);
      for (std::size_t i = 0; i < c.n_; ++i) qd[i] = (qp[i] - qm[i]) / (2 * h);
      const PathSample ps = c.path_.sample(tl);
      need_s = c.ramp_time(ps.pen_down, ps.v_m_s.norm(), qd);
      std::array<Joints, 5> to{};
      const std::size_t n = c.park_legs(q_top, to);
      count = 0;
      for (std::size_t k = n; k-- > 1;) legs[count++] = to[k - 1];
      legs[count++] = q_top;
      leg = 0;
      leg_from = c.ref_;
      t0 = t;
      T = c.move_time(leg_from, legs[0]);
      c.seed_ = d;
      stage = Stage::returning;
      return;
    }
    case Stage::returning: {
      if (!follow(c, t, r)) return;
      // At the hop's top: the path goes on from there, from rest.
      const double tl = c.stop_top_t_[stop];
      const double shift = (t - tl) - c.t_approach_end_;
      c.t_approach_end_ += shift;
      c.t_draw_end_ += shift;
      c.t_return_end_ += shift;
      c.changed_s_ += shift;
      c.tp_last_ = tl;
      c.at_change_ = false;
      Draw dr;
      dr.T = need_s;
      dr.ramp = need_s >= 2 * in.dt_s ? Draw::Ramp::speeding : Draw::Ramp::none;
      dr.t0 = t;
      dr.after_change = true;
      c.next(dr);
      return;
    }
  }
}

// ret: the drawing (or the touch-off) ends at the rest pose, by its waypoints; without one,
// back where the arm started, then a short hold.
inline void Controller::Return::reference(Controller& c, const CycleInput& in, const Joints&,
                                          Reference& r) noexcept {
  const double t = in.t_s;
  if (c.m_.has_rest) {
    c.begin_rest(t);
    r.q = c.ref_;
    return;
  }
  c.joint_move(c.q_end_, c.q_home_, c.t_return_end_ - c.t_draw_end_, t - c.t_draw_end_, r.q, r.qd,
               r.qdd);
  c.ref_table_ = c.table_of(r.q);
  if (t >= c.t_return_end_) {
    c.reason_ = StopReason::done;
    c.next(StopHold{t});
  }
}

inline void Controller::StopLift::reference(Controller& c, const CycleInput& in, const Joints&,
                                            Reference& r) noexcept {
  const double t = in.t_s;
  const double x = std::clamp((t - t0) / T, 0.0, 1.0);
  const double s = cosine_step(x);
  if (!c.reach(from + Vector3d(0, 0, dz * s), r.q)) r.q = c.ref_;  // cannot lift
  if (x >= 1.0) c.next(StopHold{t});
}

inline void Controller::StopHold::reference(Controller& c, const CycleInput& in, const Joints&,
                                            Reference& r) noexcept {
  const double t = in.t_s;
  r.q = c.ref_;
  const double hold = c.reason_ == StopReason::done ? 0.2 : c.m_.stop_hold_s;
  if (t - t0 < hold) return;
  if (!c.m_.has_rest || c.reason_ == StopReason::done) {
    c.next(Finished{});
    return;
  }
  c.begin_rest(t);  // a stop ends at the rest pose too
}

inline void Controller::Rest::reference(Controller& c, const CycleInput& in, const Joints&,
                                        Reference& r) noexcept {
  const double t = in.t_s;
  c.joint_move(from, legs[leg], T, t - t0, r.q, r.qd, r.qdd);
  c.ref_table_ = c.table_of(r.q);
  if (t - t0 < T) return;
  if (leg + 1 >= count) {
    if (c.reason_ == StopReason::none) c.reason_ = StopReason::done;
    c.next(Finished{});
    return;
  }
  from = legs[leg];
  ++leg;
  t0 = t;
  T = c.move_time(from, legs[leg]);
}

}  // namespace sketchbot::rt
