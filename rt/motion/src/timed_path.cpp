#include "sketchbot/motion/timed_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sketchbot/kinematics/ik.hpp"

namespace sketchbot::motion {

using Eigen::Vector3d;
using kinematics::DrivenJoints;
using kinematics::IkStatus;

const char* to_string(SegmentKind k) noexcept {
  switch (k) {
    case SegmentKind::draw:
      return "draw";
    case SegmentKind::lift:
      return "lift";
    case SegmentKind::travel:
      return "travel";
    case SegmentKind::lower:
      return "lower";
  }
  return "?";
}

void Segment::at(double tau, double& d, double& v) const noexcept {
  if (tau < t_acc_s) {
    d = v_entry * tau + 0.5 * accel * tau * tau;
    v = v_entry + accel * tau;
  } else if (tau < t_acc_s + t_cruise_s) {
    d = (v_peak * v_peak - v_entry * v_entry) / (2 * accel) + v_peak * (tau - t_acc_s);
    v = v_peak;
  } else {
    const double left = std::max(0.0, duration_s() - tau);  // time to the segment's end
    d = length_m - (v_exit * left + 0.5 * accel * left * left);
    v = v_exit + accel * left;
  }
  d = std::clamp(d, 0.0, length_m);
}

namespace {

// A segment from a to b with the given speeds; fills the profile.
Segment make_segment(SegmentKind kind, int stroke, int point, const Vector3d& a, const Vector3d& b,
                     double v0, double v1, double vmax, double accel) {
  Segment s;
  s.kind = kind;
  s.stroke = stroke;
  s.point = point;
  s.from_m = a;
  s.to_m = b;
  s.length_m = (b - a).norm();
  s.dir = s.length_m > 0 ? Vector3d((b - a) / s.length_m) : Vector3d::UnitX();
  s.accel = accel;
  const double L = s.length_m;
  v0 = std::min(v0, vmax);
  v1 = std::min(v1, vmax);
  // Highest speed reachable between the two ends, capped by the cruise speed.
  const double vp =
      std::min(vmax, std::sqrt(std::max(0.0, (2 * accel * L + v0 * v0 + v1 * v1) / 2)));
  const double d_acc = std::max(0.0, (vp * vp - v0 * v0) / (2 * accel));
  const double d_dec = std::max(0.0, (vp * vp - v1 * v1) / (2 * accel));
  s.v_entry = v0;
  s.v_exit = v1;
  s.v_peak = vp;
  s.t_acc_s = (vp - v0) / accel;
  s.t_dec_s = (vp - v1) / accel;
  s.t_cruise_s = vp > 0 ? std::max(0.0, L - d_acc - d_dec) / vp : 0.0;
  return s;
}

struct Limits {
  double speed, accel;
};

// A pen-down polyline: junction speeds, then backward and forward passes.
std::vector<Segment> draw_block(const std::vector<Vector3d>& pts, int stroke, Limits lim,
                                double deviation_m) {
  std::vector<Vector3d> p;
  std::vector<int> index;
  for (std::size_t i = 0; i < pts.size(); ++i) {
    if (p.empty() || (pts[i] - p.back()).norm() > 1e-9) {
      p.push_back(pts[i]);
      index.push_back(static_cast<int>(i));
    }
  }
  std::vector<Segment> out;
  if (p.size() < 2) return out;
  const std::size_t n = p.size() - 1;  // segments
  std::vector<double> v(p.size(), 0.0);
  for (std::size_t i = 1; i < n; ++i) {
    const Vector3d u1 = (p[i] - p[i - 1]).normalized();
    const Vector3d u2 = (p[i + 1] - p[i]).normalized();
    const double cos_interior = std::clamp(-u1.dot(u2), -1.0, 1.0);
    const double s = std::sqrt((1 - cos_interior) / 2);  // sin(θ/2), θ interior angle
    v[i] = s >= 1 - 1e-9 ? lim.speed
                         : std::min(lim.speed, std::sqrt(lim.accel * deviation_m * s / (1 - s)));
  }
  for (std::size_t i = n; i-- > 0;) {
    v[i] =
        std::min(v[i], std::sqrt(v[i + 1] * v[i + 1] + 2 * lim.accel * (p[i + 1] - p[i]).norm()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    v[i + 1] =
        std::min(v[i + 1], std::sqrt(v[i] * v[i] + 2 * lim.accel * (p[i + 1] - p[i]).norm()));
  }
  for (std::size_t i = 0; i < n; ++i) {
    out.push_back(make_segment(SegmentKind::draw, stroke, index[i], p[i], p[i + 1], v[i], v[i + 1],
                               lim.speed, lim.accel));
  }
  return out;
}

struct Move {
  SegmentKind kind;
  int stroke;
  Vector3d a, b;
};

std::vector<Segment> pen_up_block(const std::vector<Move>& moves, Limits lim) {
  std::vector<Segment> out;
  for (const Move& m : moves) {
    if ((m.b - m.a).norm() <= 1e-9) continue;
    out.push_back(make_segment(m.kind, m.stroke, 0, m.a, m.b, 0, 0, lim.speed, lim.accel));
  }
  return out;
}

// Sampled peak of |joint speed| / limit over a block; 0 when nothing could be solved.
double joint_speed_ratio(const std::vector<Segment>& block, const PathGeometry& g) {
  double worst = 0;
  DrivenJoints seed = DrivenJoints::Zero();
  bool have_seed = false;
  DrivenJoints prev = DrivenJoints::Zero();
  bool have_prev = false;
  constexpr double dt = 0.002;
  // Bounded samples per segment, whatever its duration (a 10 min segment is sampled coarser).
  constexpr double kMaxSteps = 300000;
  for (const Segment& s : block) {
    const double T = s.duration_s();
    if (!std::isfinite(T)) return std::numeric_limits<double>::infinity();
    const int steps = static_cast<int>(std::clamp(std::ceil(T / dt), 1.0, kMaxSteps));
    for (int k = 0; k <= steps; ++k) {
      const double tau = T * k / steps;
      double d, v;
      s.at(tau, d, v);
      const Vector3d p = s.from_m + s.dir * d;
      DrivenJoints q;
      if (table_ik(g, p, have_seed ? seed : DrivenJoints::Zero(), q) != IkStatus::ok) {
        have_prev = false;
        continue;
      }
      seed = q;
      have_seed = true;
      const double h = T / steps;
      if (have_prev && k > 0 && h > 0) {
        for (int j = 0; j < 3; ++j) {
          worst = std::max(
              worst, std::abs(q[j] - prev[j]) / h / g.max_speed_rad_s[static_cast<std::size_t>(j)]);
        }
      }
      prev = q;
      have_prev = true;
    }
  }
  return worst;
}

}  // namespace

Result<TimedPath> TimedPath::build(const Plan& plan, const config::MotionConfig& motion,
                                   const PathGeometry& g) {
  return build_impl(plan, motion, &g, g.drawing_height_m, g.lift_m);
}

Result<TimedPath> TimedPath::build_planar(const Plan& plan, const config::MotionConfig& motion,
                                          double lift_m) {
  return build_impl(plan, motion, nullptr, 0.0, lift_m);
}

Result<TimedPath> TimedPath::build_impl(const Plan& plan, const config::MotionConfig& motion,
                                        const PathGeometry* g, double z, double lift_m) {
  if (plan.strokes.empty()) return fail("the plan has no strokes");
  std::string error;
  const double up = z + lift_m;
  auto at = [](const std::array<double, 2>& xy, double height) {
    return Vector3d(xy[0], xy[1], height);
  };
  TimedPath path;
  path.strokes_ = static_cast<int>(plan.strokes.size());
  double t = 0;
  auto append = [&](auto make, Limits lim) -> bool {
    std::vector<Segment> block = make(lim);
    for (int attempt = 0; attempt < 12; ++attempt) {
      const double r = g ? joint_speed_ratio(block, *g) : 0.0;
      if (r <= 0.95) break;
      if (attempt == 11) {
        error = "the joint speed limits cannot be met even at a fraction of the configured speeds";
        return false;
      }
      const double k = 0.95 / r * 0.97;
      lim.speed *= k;
      lim.accel *= k * k;
      block = make(lim);
    }
    for (Segment& s : block) {
      s.t_start_s = t;
      t += s.duration_s();
      (s.pen_down() ? path.down_m_ : path.up_m_) += s.length_m;
      path.segments_.push_back(s);
    }
    return true;
  };
  const Limits draw{motion.draw_speed_m_s, motion.draw_accel_m_s2};
  const Limits travel{motion.travel_speed_m_s, motion.travel_accel_m_s2};
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const Stroke& st = plan.strokes[i];
    const int si = static_cast<int>(i);
    // Pen-up moves before the stroke: from the previous stroke's end (or, for the first,
    // from above its own start) lifted, over, and down.
    std::vector<Move> moves;
    const Vector3d start = at(st.points_m.front(), z);
    if (i > 0) {
      const Vector3d prev_end = at(plan.strokes[i - 1].points_m.back(), z);
      moves.push_back(
          {SegmentKind::lift, si - 1, prev_end, at(plan.strokes[i - 1].points_m.back(), up)});
      moves.push_back({SegmentKind::travel, si, at(plan.strokes[i - 1].points_m.back(), up),
                       at(st.points_m.front(), up)});
    }
    moves.push_back({SegmentKind::lower, si, at(st.points_m.front(), up), start});
    if (!append([&](Limits l) { return pen_up_block(moves, l); }, travel)) return fail(error);
    std::vector<Vector3d> pts;
    for (const auto& xy : st.points_m) pts.push_back(at(xy, z));
    if (!append([&](Limits l) { return draw_block(pts, si, l, motion.junction_deviation_m); },
                draw)) {
      return fail(error);
    }
  }
  const Vector3d last = at(plan.strokes.back().points_m.back(), z);
  const std::vector<Move> final_lift = {
      {SegmentKind::lift, path.strokes_ - 1, last, at(plan.strokes.back().points_m.back(), up)}};
  if (!append([&](Limits l) { return pen_up_block(final_lift, l); }, travel)) return fail(error);
  if (path.segments_.empty()) return fail("every stroke of the plan has zero length");
  if (!(t <= kMaxPathDurationS)) {
    return fail("the path would take " + std::to_string(t / 3600) +
                " h, over the 24 h a drawing may take (speeds too low?)");
  }
  path.duration_s_ = t;
  return path;
}

PathSample TimedPath::sample(double t) const noexcept {
  PathSample out;
  if (segments_.empty()) {
    out.done = true;
    return out;
  }
  if (t >= duration_s_) {
    const Segment& s = segments_.back();
    out.p_m = s.to_m;
    out.pen_down = false;
    out.stroke = s.stroke;
    out.segment = static_cast<int>(segments_.size() - 1);
    out.done = true;
    return out;
  }
  if (t < 0) t = 0;
  if (cursor_ >= segments_.size() || segments_[cursor_].t_start_s > t) {
    // Jumped back: binary search for the last segment starting at or before t.
    std::size_t lo = 0, hi = segments_.size();
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (segments_[mid].t_start_s <= t ? lo : hi) = mid;
    }
    cursor_ = lo;
  }
  while (cursor_ + 1 < segments_.size() && segments_[cursor_].t_end_s() <= t) ++cursor_;
  const Segment& s = segments_[cursor_];
  double d, v;
  s.at(t - s.t_start_s, d, v);
  out.p_m = s.from_m + s.dir * d;
  out.v_m_s = s.dir * v;
  out.pen_down = s.pen_down();
  out.stroke = s.stroke;
  out.segment = static_cast<int>(cursor_);
  return out;
}

}  // namespace sketchbot::motion
