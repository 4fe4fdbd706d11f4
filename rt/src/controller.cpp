#include "sketchbot/rt/controller.hpp"

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdio>
#include <numbers>

#include "controller_detail.hpp"
#include "sketchbot/kinematics/fk.hpp"

namespace sketchbot::rt {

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
    c.model = j.model;
    m.joints.push_back(std::move(c));
  }
  m.approach_speed_fraction = cfg.motion.approach_speed_fraction;
  m.feedforward = cfg.feedforward;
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
  m.has_change_pose = !cfg.safety.pen_change_pose_rad.empty();
  for (std::size_t i = 0; i < cfg.safety.pen_change_pose_rad.size() && i < hal::kMaxJoints; ++i)
    m.change_rad[i] = cfg.safety.pen_change_pose_rad[i];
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

std::size_t Controller::park_legs(const Joints& q, std::array<Joints, 5>& legs) const noexcept {
  if (!m_.has_rest && !m_.has_change_pose) return 0;
  const std::size_t n = rest_legs(q, legs);
  if (m_.has_change_pose) legs[n - 1] = m_.change_rad;
  return n;
}

Result<> Controller::set_stops(const DrawStops& stops) {
  stop_count_ = 0;
  const auto& segs = path_.segments();
  int last = -1;
  for (std::size_t k = 0; k < std::min(stops.count, kMaxDrawStops); ++k) {
    const int after = stops.at[k].after_stroke;
    if (after <= last || after + 1 >= path_.stroke_count())
      return fail("a stop after stroke " + std::to_string(after + 1) + " of " +
                  std::to_string(path_.stroke_count()) + " (stops go between strokes, in order)");
    last = after;
    // The lift off the stroke's end (the pen at rest on the paper at its start), and the
    // hop's highest point after it, where the drawing goes on.
    std::size_t i = 0;
    while (i < segs.size() &&
           !(segs[i].kind == motion::SegmentKind::lift && segs[i].stroke == after))
      ++i;
    if (i == segs.size())
      return fail("no hop after stroke " + std::to_string(after + 1) + " to stop in");
    const double t0 = segs[i].t_start_s;
    double t_end = t0;
    for (std::size_t j = i; j < segs.size() && segs[j].kind != motion::SegmentKind::draw; ++j)
      t_end = segs[j].t_end_s();
    double top_z = -1e300, top_t = t0;
    for (double t = t0; t <= t_end; t += 0.001) {
      const double z = path_.sample(t).p_m.z();
      if (z > top_z + 1e-4) {
        top_z = z;
        top_t = t;
      }
    }
    // Without a park pose: straight up above the stroke's end, as high as the arm reaches
    // (up to kChangeRiseM over the lift).
    double rise = 0;
    if (!m_.has_rest && !m_.has_change_pose) {
      const Vector3d at = path_.sample(t0).p_m;
      kinematics::DrivenJoints d = seed_, q;
      for (double r = kChangeRiseM; r > 0; r -= 0.005) {
        if (table_ik(g_, Vector3d(at.x(), at.y(), clear_z() + r), d, q) == IkStatus::ok &&
            table_ik(g_, Vector3d(at.x(), at.y(), clear_z() + r / 2), d, q) == IkStatus::ok) {
          rise = r;
          break;
        }
      }
    }
    stop_rise_[stop_count_] = rise;
    stop_t_[stop_count_] = t0;
    stop_top_t_[stop_count_] = top_t;
    stop_seg_[stop_count_] = static_cast<int>(i);
    ++stop_count_;
  }
  (void)path_.sample(0.0);  // the cursor back at the start
  return ok();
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

double Controller::plan_approach(Approach& a) {
  a.count = 0;
  if (m_.has_rest && m_.rest_via_count > 0) {
    std::array<Joints, 5> legs{};
    const std::size_t n = rest_legs(q_start_, legs);  // L0 .. L(n-2), rest
    for (std::size_t k = n - 1; k-- > 0;) a.legs[a.count++] = legs[k];
  }
  a.legs[a.count++] = q_start_;
  double total = 0;
  Joints from = q_home_;
  for (std::size_t k = 0; k < a.count; ++k) {
    a.T[k] = move_time(from, a.legs[k]);
    total += a.T[k];
    from = a.legs[k];
  }
  return total;
}

void Controller::begin_rest(double t) noexcept {
  Rest r;
  r.count = rest_legs(ref_, r.legs);
  r.from = ref_;
  r.t0 = t;
  r.T = move_time(ref_, r.legs[0]);
  next(r);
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
  Approach approach;
  t_approach_end_ = plan_approach(approach);
  t_draw_end_ = t_approach_end_ + path_.duration_s();
  t_return_end_ = t_draw_end_ + (m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
  phase_ = approach;
  has_next_ = false;
  reason_ = StopReason::none;
  stopping_for_ = StopReason::none;
  fault_joint_ = -1;
  supervisor_.reset();
  ref_ = q_home_;
  ref_table_ = table_of(q_home_);
  anchored_ = false;
  tp_last_ = 0;
  seg_last_ = -1;
  path_done_ = false;
  paused_s_ = 0;
  pauses_ = 0;
  next_stop_ = 0;
  pause_polarity_ = false;
  at_change_ = false;
  changes_ = 0;
  changed_s_ = 0;
  stalled_ns_ = 0;
  probe_done_ = 0;
  probe_.count = std::min(probe_.count, kMaxProbePoints);
  return ok();
}

bool Controller::begin_stop(StopReason r, int joint, double t) noexcept {
  const Phase now = pending();
  if (now == Phase::finished) return false;
  if (now == Phase::stop_lift || now == Phase::stop_hold || now == Phase::rest) {
    // Already stopping: another stop request or the overrun bucket changes nothing, nor does
    // the fault that started this stop, still present. A new fault (another check, or the same
    // check on another joint) escalates to limp at once: the stop's own motion is no longer
    // trusted (a stuck encoder must not be driven for another stop_lift_s + stop_hold_s).
    if (r == StopReason::signal || r == StopReason::button || r == StopReason::overrun)
      return false;
    if (r == reason_ && joint == fault_joint_) return false;
    if (reason_ != StopReason::done) stopping_for_ = reason_;
    reason_ = r;
    fault_joint_ = joint;
    return true;
  }
  reason_ = r;
  fault_joint_ = joint;
  // Over the paper (drawing, paused, touching off) the pen goes up to one lift above it from
  // wherever it is: on the paper, in a hop (a short one stays low), in a pause's lift or
  // landing, in a touch-off's descent or retract. The joint-space moves (approach, return,
  // rest) keep the set-up's own way off the table.
  const bool over_paper =
      now == Phase::draw || now == Phase::pause || now == Phase::probe || now == Phase::change;
  StopLift lift;
  lift.t0 = t;
  lift.from = ref_table_;
  lift.dz = over_paper ? std::max(0.0, clear_z() - lift.from.z()) : 0.0;
  lift.T = lift_time(lift.dz);
  if (lift.dz > 1e-9) {
    next(lift);
  } else {
    next(StopHold{t});
  }
  return false;
}

Progress Controller::progress() const noexcept {
  Progress p;
  p.paused_s = paused_s_;
  p.pauses = pauses_;
  p.changes = changes_;
  p.changed_s = changed_s_;
  p.at_change = at_change_;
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
