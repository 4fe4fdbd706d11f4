// The timed path's speed profile (timed_path_detail.hpp): speed caps from the limits and the
// joints, joint acceleration bounds, backward and forward passes on v², the knots' times.
#include <algorithm>
#include <cmath>

#include "sketchbot/kinematics/ik.hpp"
#include "timed_path_detail.hpp"

namespace sketchbot::motion::detail {

using Eigen::Vector3d;
using kinematics::DrivenJoints;
using kinematics::IkStatus;
using Knot = TimedPath::Knot;

namespace {

constexpr double kJointLimitShare = 0.95;  // of a joint's limits, for what lies between knots

// |cs·u + d·x_start| ≤ alpha and |ce·u + e·x_end| ≤ alpha: one joint's acceleration bound on an
// interval of constant s̈ = u, x = ṡ² at its ends.
struct Bound {
  double cs, d, ce, e, alpha;
};

// The bounds on each interval: its speed cap and tangential acceleration, and with an arm the
// joints at the knots (IK, seeded along the path), their speeds per metre of path, and their
// accelerations q̈ = q'·s̈ + q''·ṡ².
struct GridBounds {
  std::vector<double> cap, a;
  std::vector<DrivenJoints> qs;  ///< at the knots (with an arm)
  std::vector<char> q_ok;        ///< the IK solved the knot (else preflight reports it)
  bool joint_accel = false;
  std::vector<std::array<Bound, 3>> jb;
  std::vector<char> jb_ok;
};

void speed_caps(const std::vector<Segment>& segs, const std::vector<Knot>& kn,
                const config::MotionConfig& motion, const PathGeometry* g, GridBounds& b) {
  const std::size_t N = kn.size();
  b.cap.resize(N - 1);
  b.a.resize(N - 1);
  for (std::size_t i = 0; i + 1 < N; ++i) {
    const Segment& s = segs[static_cast<std::size_t>(kn[i].segment)];
    b.cap[i] = s.pen_down() ? motion.draw_speed_m_s : motion.travel_speed_m_s;
    b.a[i] = s.pen_down() ? motion.draw_accel_m_s2 : motion.travel_accel_m_s2;
    if (s.arc) b.cap[i] = std::min(b.cap[i], std::sqrt(b.a[i] * s.radius_m));
  }
  if (!g) return;
  b.qs.assign(N, DrivenJoints::Zero());
  b.q_ok.assign(N, 0);
  DrivenJoints seed = DrivenJoints::Zero();
  for (std::size_t i = 0; i < N; ++i) {
    const Segment& s = segs[static_cast<std::size_t>(kn[i].segment)];
    Vector3d p, t;
    s.at(kn[i].s_m - s.s_start_m, p, t);
    if (table_ik(*g, p, seed, b.qs[i]) == IkStatus::ok) {
      b.q_ok[i] = 1;
      seed = b.qs[i];
    }
  }
  // The joint speeds per metre of path: the bound where they bind.
  for (std::size_t i = 0; i + 1 < N; ++i) {
    if (!b.q_ok[i] || !b.q_ok[i + 1]) continue;
    const double ds = kn[i + 1].s_m - kn[i].s_m;
    for (int jt = 0; jt < 3; ++jt) {
      const double dq = std::abs(b.qs[i + 1][jt] - b.qs[i][jt]);
      if (dq > 0) {
        b.cap[i] =
            std::min(b.cap[i],
                     kJointLimitShare * g->max_speed_rad_s[static_cast<std::size_t>(jt)] * ds / dq);
      }
    }
  }
}

// q' and q'' at both ends of each interval come from IK at two more points inside it
// (one-sided second-order differences, so a corner's change of curvature at a piece junction is
// not averaged away).
void joint_accel_bounds(const std::vector<Segment>& segs, const std::vector<Knot>& kn,
                        const PathGeometry* g, GridBounds& b) {
  b.joint_accel = g && std::any_of(g->max_accel_rad_s2.begin(), g->max_accel_rad_s2.end(),
                                   [](double v) { return v > 0; });
  if (!b.joint_accel) return;
  const std::size_t N = kn.size();
  b.jb.resize(N - 1);
  b.jb_ok.assign(N - 1, 0);
  for (std::size_t i = 0; i + 1 < N; ++i) {
    if (!b.q_ok[i] || !b.q_ok[i + 1]) continue;
    const Segment& seg = segs[static_cast<std::size_t>(kn[i].segment)];
    const double s0 = kn[i].s_m - seg.s_start_m, s1 = kn[i + 1].s_m - seg.s_start_m;
    const double h = std::min(5e-5, (s1 - s0) / 4);
    DrivenJoints qa, qb, qc, qd;
    Vector3d p, tangent;
    bool ok = true;
    auto solve = [&](double d, const DrivenJoints& near, DrivenJoints& q) {
      seg.at(d, p, tangent);
      ok = ok && table_ik(*g, p, near, q) == IkStatus::ok;
    };
    solve(s0 + h, b.qs[i], qa);
    solve(s0 + 2 * h, qa, qb);
    solve(s1 - 2 * h, b.qs[i + 1], qc);
    solve(s1 - h, b.qs[i + 1], qd);
    if (!ok) continue;
    b.jb_ok[i] = 1;
    for (int jt = 0; jt < 3; ++jt) {
      const double alpha = g->max_accel_rad_s2[static_cast<std::size_t>(jt)];
      if (!(alpha > 0)) {
        b.jb[i][static_cast<std::size_t>(jt)] = Bound{0, 0, 0, 0, 1e300};
        continue;
      }
      const double q0 = b.qs[i][jt], q1 = qa[jt], q2 = qb[jt];
      const double r0 = b.qs[i + 1][jt], r1 = qd[jt], r2 = qc[jt];
      b.jb[i][static_cast<std::size_t>(jt)] = Bound{
          (-3 * q0 + 4 * q1 - q2) / (2 * h), (q0 - 2 * q1 + q2) / (h * h),
          (3 * r0 - 4 * r1 + r2) / (2 * h), (r0 - 2 * r1 + r2) / (h * h), kJointLimitShare * alpha};
    }
  }
}

// The values of one unknown y that bounds |A·y + B| ≤ alpha allow.
struct Range {
  double lo = 0, hi;
  void add(double A, double B, double alpha) {
    if (A > 0) {
      hi = std::min(hi, (alpha - B) / A);
      lo = std::max(lo, (-alpha - B) / A);
    } else if (A < 0) {
      hi = std::min(hi, (-alpha - B) / A);
      lo = std::max(lo, (alpha - B) / A);
    } else if (std::abs(B) > alpha) {
      hi = -1;  // cannot hold whatever y is
    }
  }
  [[nodiscard]] double pick() const { return hi >= lo ? hi : std::max(0.0, std::min(hi, lo)); }
};

// 3. Backward and forward passes on x = v². Every bound of an interval is linear in the one
// unknown x of a step; the step takes the largest x they allow.
std::vector<double> speed_passes(const std::vector<Knot>& kn, const std::vector<char>& stop,
                                 const GridBounds& b) {
  const std::size_t N = kn.size();
  std::vector<double> x(N);
  for (std::size_t i = 0; i < N; ++i) {
    const double vl =
        stop[i] ? 0.0 : std::min(i > 0 ? b.cap[i - 1] : 0.0, i + 1 < N ? b.cap[i] : 0.0);
    x[i] = vl * vl;
  }
  // Backward: the largest x[i] from which some x[i + 1] in [0, its bound] is reachable under
  // the interval's bounds. Without joint accelerations that is x[i + 1] = its bound; with them
  // the end's bound depends on x[i + 1] too, so a few values of it are tried (x = u = 0 always
  // holds, so the reachable x[i] form an interval from 0: the forward pass stays inside it).
  for (std::size_t i = N - 1; i-- > 0;) {
    const double h = 2 * (kn[i + 1].s_m - kn[i].s_m);
    if (!(b.joint_accel && b.jb_ok[i])) {
      x[i] = std::min(x[i], x[i + 1] + b.a[i] * h);
      continue;
    }
    // x[i + 1] cannot exceed what x[i]'s own bound accelerates to.
    const double z_max = std::min(x[i + 1], x[i] + b.a[i] * h);
    double best = -1;
    for (int k = 0; k <= 16; ++k) {
      const double X = z_max * (1 - k / 16.0);
      Range r{0, x[i]};
      r.add(-1 / h, X / h, b.a[i]);  // the tangential acceleration u = (X − y)/h
      for (const Bound& jb : b.jb[i]) {
        r.add(jb.d - jb.cs / h, jb.cs * X / h, jb.alpha);
        r.add(-jb.ce / h, jb.ce * X / h + jb.e * X, jb.alpha);
      }
      if (r.hi >= r.lo) best = std::max(best, r.hi);
    }
    x[i] = std::max(0.0, best);  // best ≥ 0: X = y = 0 holds every bound
  }
  for (std::size_t i = 0; i + 1 < N; ++i) {  // z = x[i + 1] with Y = x[i] known
    const double h = 2 * (kn[i + 1].s_m - kn[i].s_m), Y = x[i];
    Range r{0, x[i + 1]};
    r.add(1 / h, -Y / h, b.a[i]);
    if (b.joint_accel && b.jb_ok[i]) {
      for (const Bound& jb : b.jb[i]) {
        r.add(jb.cs / h, -jb.cs * Y / h + jb.d * Y, jb.alpha);
        r.add(jb.ce / h + jb.e, -jb.ce * Y / h, jb.alpha);
      }
    }
    x[i + 1] = r.pick();  // hi < lo only by rounding at a vertex of the bounds
  }
  return x;
}

// The knots' speeds and times from x = v²; the path's duration.
Result<double> knot_times(std::vector<Knot>& kn, const std::vector<double>& x) {
  const std::size_t N = kn.size();
  std::vector<double> v(N);
  for (std::size_t i = 0; i < N; ++i) v[i] = std::sqrt(std::max(0.0, x[i]));
  double t = 0;
  for (std::size_t i = 0; i < N; ++i) {
    kn[i].v_m_s = v[i];
    kn[i].t_s = t;
    if (i + 1 == N) break;
    const double ds = kn[i + 1].s_m - kn[i].s_m;
    const double vs = v[i] + v[i + 1];
    if (!(vs > 0)) return fail("the path has a piece it cannot time (two stops in one interval)");
    t += 2 * ds / vs;
    kn[i].accel = (v[i + 1] * v[i + 1] - v[i] * v[i]) / (2 * ds);
    if (!(t <= kMaxPathDurationS)) break;
  }
  if (!(t <= kMaxPathDurationS)) {
    return fail(
        "the path would take more than 24 h, the longest a drawing may take (speeds too "
        "low, or joint speed limits that bind everywhere?)");
  }
  return t;
}

}  // namespace

Result<double> time_knots(const std::vector<Segment>& segs, std::vector<Knot>& kn,
                          const std::vector<char>& stop, const config::MotionConfig& motion,
                          const PathGeometry* g) {
  GridBounds bounds;
  speed_caps(segs, kn, motion, g, bounds);
  joint_accel_bounds(segs, kn, g, bounds);
  return knot_times(kn, speed_passes(kn, stop, bounds));
}

}  // namespace sketchbot::motion::detail
