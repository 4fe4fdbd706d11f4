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

void Segment::at(double d, Vector3d& p, Vector3d& tangent) const noexcept {
  d = std::clamp(d, 0.0, length_m);
  if (!arc) {
    p = from_m + dir * d;
    tangent = dir;
    return;
  }
  const double a = d / radius_m;
  const double c = std::cos(a), s = std::sin(a);
  p = center_m + radius_m * (c * e1 + s * e2);
  tangent = -s * e1 + c * e2;
}

namespace {

constexpr double kCollinearRad = 1e-6;        // a smaller turn needs no arc
constexpr double kReversalRad = M_PI - 1e-3;  // a larger turn is a sharp corner: stop there
constexpr double kJointLimitShare = 0.95;     // of a joint's limits, for what lies between knots
constexpr double kArcStepRad = M_PI / 24;     // the most an arc turns between two knots

// The pieces of the path as they are appended, and where the pen must be at rest.
struct Pieces {
  std::vector<Segment> segs;
  std::vector<char> stop_before;  // the junction before the piece is sharp (or the path start)
  double s = 0;
  void push(Segment seg, bool stop) {
    seg.s_start_m = s;
    s += seg.length_m;
    segs.push_back(seg);
    stop_before.push_back(stop ? 1 : 0);
  }
};

struct PieceInfo {
  SegmentKind kind;
  int stroke;
  int point;
};

Segment piece(const PieceInfo& info) {
  Segment s;
  s.kind = info.kind;
  s.stroke = info.stroke;
  s.point = info.point;
  return s;
}

Segment line(const PieceInfo& info, const Vector3d& a, const Vector3d& b) {
  Segment s = piece(info);
  s.from_m = a;
  s.to_m = b;
  s.length_m = (b - a).norm();
  s.dir = s.length_m > 0 ? Vector3d((b - a) / s.length_m) : Vector3d::UnitX();
  return s;
}

// The tangent arc from t1 (heading u1) turning by phi toward heading u2, tangent length l.
Segment fillet(const PieceInfo& info, const Vector3d& t1, const Vector3d& u1, const Vector3d& u2,
               double phi, double l) {
  Segment s = piece(info);
  s.arc = true;
  s.radius_m = l / std::tan(phi / 2);
  const Vector3d n = (u2 - u1.dot(u2) * u1).normalized();  // toward the centre
  s.center_m = t1 + s.radius_m * n;
  s.e1 = -n;
  s.e2 = u1;
  s.dir = u1;
  s.from_m = t1;
  s.length_m = s.radius_m * phi;
  Vector3d tangent;
  s.at(s.length_m, s.to_m, tangent);
  return s;
}

// Appends the polyline p as lines with a fillet at each interior corner. tangent_len(phi) is
// the wanted tangent length of a corner turning by phi (capped at half of either neighbour);
// info(i, arc) names the piece of segment i, or of the arc at vertex i. The pen rests at p's
// ends and at every sharp corner.
template <class Info, class TangentLen>
void add_polyline(Pieces& out, const std::vector<Vector3d>& p, Info info, TangentLen tangent_len) {
  const std::size_t n = p.size() - 1;
  std::vector<Vector3d> u(n);
  std::vector<double> len(n);
  for (std::size_t i = 0; i < n; ++i) {
    len[i] = (p[i + 1] - p[i]).norm();
    u[i] = (p[i + 1] - p[i]) / len[i];
  }
  // Per interior vertex: its turn, its tangent length; a sharp corner has phi < 0.
  std::vector<double> phi(p.size(), 0.0), tl(p.size(), 0.0);
  for (std::size_t i = 1; i < n; ++i) {
    const double a = std::acos(std::clamp(u[i - 1].dot(u[i]), -1.0, 1.0));
    if (a < kCollinearRad) continue;
    const double l =
        a > kReversalRad ? 0.0 : std::min({tangent_len(a), 0.5 * len[i - 1], 0.5 * len[i]});
    if (!(l > 1e-12)) {
      phi[i] = -1;  // sharp
      continue;
    }
    phi[i] = a;
    tl[i] = l;
  }
  bool stop = true;
  Vector3d cur = p[0];
  for (std::size_t i = 0; i < n; ++i) {
    const std::size_t v = i + 1;  // the vertex this segment runs into
    const bool filleted = v < n && phi[v] > 0;
    const Vector3d end = filleted ? Vector3d(p[v] - u[i] * tl[v]) : p[v];
    if ((end - cur).norm() > 1e-12) {
      out.push(line(info(i, false), cur, end), stop);
      stop = false;
    }
    cur = end;
    if (v == n) break;
    if (filleted) {
      Segment a = fillet(info(v, true), end, u[i], u[v], phi[v], tl[v]);
      cur = a.to_m;
      out.push(a, stop);
      stop = false;
    } else if (phi[v] < 0) {
      stop = true;
      cur = p[v];
    }
  }
}

// The pieces of a hop whose level run is segment `level`: before it the lift (named by the
// stroke before), after it the lowering (by the stroke after); an arc at vertex v joins
// segments v − 1 and v.
auto hop_piece(std::size_t level, int before, int after) {
  return [=](std::size_t i, bool arc) {
    const SegmentKind k = (arc ? i <= level : i < level) ? SegmentKind::lift
                          : !arc && i == level           ? SegmentKind::travel
                                                         : SegmentKind::lower;
    return PieceInfo{k, k == SegmentKind::lift ? before : after, 0};
  };
}

struct Hop {
  const config::MotionConfig& m;
  double lift_m;
  [[nodiscard]] double r_max() const {
    return m.travel_speed_m_s * m.travel_speed_m_s / m.travel_accel_m_s2;
  }

  // From a (the end of stroke `before`) to b (the start of stroke `after`), both on the paper.
  void add(Pieces& out, const Vector3d& a, const Vector3d& b, int before, int after) const {
    const Vector3d up = Vector3d::UnitZ();
    Vector3d d = b - a;
    d.z() = 0;
    const double D = d.norm();
    const double rm = r_max();
    auto tangent_len = [rm](double phi) { return rm * std::tan(phi / 2); };
    const bool full =
        lift_m > 2 * kTakeoffVerticalM && D >= std::max(m.short_hop_m, 2 * kTakeoffZoneM + 0.001);
    if (full) {
      const Vector3d u = d / D;
      const double hv = kTakeoffVerticalM, zone = kTakeoffZoneM;
      // The fillet over the zone's edge dips below its corner: raise the level run until the
      // fillet is at the lift height where it leaves the zone.
      double H = lift_m;
      for (int it = 0; it < 50; ++it) {
        const double steep = std::hypot(zone, H - hv);
        const double alpha = std::atan2(H - hv, zone);
        const double l = std::min({tangent_len(alpha), 0.5 * steep, 0.5 * (D - 2 * zone)});
        const double r = l / std::tan(alpha / 2);
        const double next = lift_m + 1e-7 + r - std::sqrt(std::max(0.0, r * r - l * l));
        const bool settled = std::abs(next - H) < 1e-10;
        H = next;
        if (settled) break;
      }
      const std::vector<Vector3d> p = {
          a, a + hv * up, a + zone * u + H * up, b - zone * u + H * up, b + hv * up, b};
      add_polyline(out, p, hop_piece(2, before, after), tangent_len);
      return;
    }
    const double h = std::min(lift_m, m.short_hop_height_m);
    if (D < 1e-7) {
      add_polyline(
          out, {a, a + h * up, b},
          [&](std::size_t i, bool) {
            return i == 0 ? PieceInfo{SegmentKind::lift, before, 0}
                          : PieceInfo{SegmentKind::lower, after, 0};
          },
          tangent_len);
      return;
    }
    add_polyline(out, {a, a + h * up, b + h * up, b}, hop_piece(1, before, after), tangent_len);
  }
};

// The tangent length of a pen-down corner turning by phi whose arc stays within tol of the
// polyline: the arc's middle is farthest from it, r·(1 − cos(phi/2)) from either line.
double corner_tangent_len(double phi, double tol) {
  const double gap = 1 - std::cos(phi / 2);
  if (!(gap > 0)) return std::numeric_limits<double>::infinity();
  return tol / gap * std::tan(phi / 2);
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

namespace {

using Knot = TimedPath::Knot;

// 1. The geometry: the lowering onto the first stroke, each stroke's polyline with its blended
// corners, the hops between strokes, the lift off the last.
Pieces path_pieces(const Plan& plan, const config::MotionConfig& motion, double z, double lift_m) {
  auto at = [z](const std::array<double, 2>& xy) { return Vector3d(xy[0], xy[1], z); };
  const Vector3d up = lift_m * Vector3d::UnitZ();
  const int strokes = static_cast<int>(plan.strokes.size());
  Pieces pieces;
  const Hop hop{motion, lift_m};
  const Vector3d first = at(plan.strokes.front().points_m.front());
  pieces.push(line({SegmentKind::lower, 0, 0}, first + up, first), true);
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const Stroke& st = plan.strokes[i];
    const int si = static_cast<int>(i);
    if (i > 0)
      hop.add(pieces, at(plan.strokes[i - 1].points_m.back()), at(st.points_m.front()), si - 1, si);
    std::vector<Vector3d> p;
    std::vector<int> index;
    for (std::size_t k = 0; k < st.points_m.size(); ++k) {
      const Vector3d q = at(st.points_m[k]);
      if (p.empty() || (q - p.back()).norm() > 1e-9) {
        p.push_back(q);
        index.push_back(static_cast<int>(k));
      }
    }
    if (p.size() < 2) continue;  // a dot: the pen lands and leaves
    add_polyline(
        pieces, p,
        [&](std::size_t k, bool) {
          return PieceInfo{SegmentKind::draw, si, index[k]};
        },
        [&](double phi) { return corner_tangent_len(phi, motion.corner_tolerance_m); });
  }
  const Vector3d last = at(plan.strokes.back().points_m.back());
  pieces.push(line({SegmentKind::lift, strokes - 1, 0}, last, last + up), true);
  return pieces;
}

// 2. The grid: knots along every piece (an arc's intervals turn by at most kArcStepRad, so that
// what the knots see of the joints holds between them too), and where the pen must stop.
void path_grid(const Pieces& pieces, std::vector<Knot>& kn, std::vector<char>& stop) {
  const std::vector<Segment>& segs = pieces.segs;
  for (std::size_t k = 0; k < segs.size(); ++k) {
    const Segment& s = segs[k];
    if (s.length_m <= 0) continue;
    const double turn = s.arc ? s.length_m / s.radius_m : 0.0;
    const int n = std::max({2, static_cast<int>(std::ceil(s.length_m / kKnotSpacingM)),
                            static_cast<int>(std::ceil(turn / kArcStepRad))});
    for (int j = 0; j < n; ++j) {
      Knot q;
      q.s_m = s.s_start_m + s.length_m * j / n;
      q.segment = static_cast<int>(k);
      kn.push_back(q);
      stop.push_back(j == 0 && pieces.stop_before[k]);
    }
  }
  Knot end;
  end.s_m = pieces.s;
  end.segment = static_cast<int>(segs.size() - 1);
  kn.push_back(end);
  stop.push_back(1);
}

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

// 4. Each piece's times and speeds (a piece's intervals are consecutive).
void piece_times(std::vector<Segment>& segs, const std::vector<Knot>& kn) {
  std::vector<char> seen(segs.size(), 0);
  for (std::size_t i = 0; i + 1 < kn.size(); ++i) {
    const auto k = static_cast<std::size_t>(kn[i].segment);
    Segment& s = segs[k];
    if (!seen[k]) {
      seen[k] = 1;
      s.t_start_s = kn[i].t_s;
      s.v_entry = s.v_peak = kn[i].v_m_s;
    }
    s.t_span_s = kn[i + 1].t_s - s.t_start_s;
    s.v_exit = kn[i + 1].v_m_s;
    s.v_peak = std::max({s.v_peak, kn[i].v_m_s, kn[i + 1].v_m_s});
  }
}

}  // namespace

Result<TimedPath> TimedPath::build_impl(const Plan& plan, const config::MotionConfig& motion,
                                        const PathGeometry* g, double z, double lift_m) {
  if (plan.strokes.empty()) return fail("the plan has no strokes");
  TimedPath path;
  path.strokes_ = static_cast<int>(plan.strokes.size());
  Pieces pieces = path_pieces(plan, motion, z, lift_m);
  if (pieces.s <= 0) return fail("every stroke of the plan has zero length");
  std::vector<char> stop;
  path_grid(pieces, path.knots_, stop);
  GridBounds bounds;
  speed_caps(pieces.segs, path.knots_, motion, g, bounds);
  joint_accel_bounds(pieces.segs, path.knots_, g, bounds);
  const Result<double> t = knot_times(path.knots_, speed_passes(path.knots_, stop, bounds));
  if (!t) return Error{t.error()};
  piece_times(pieces.segs, path.knots_);
  // The plan's lengths: its polylines, and the straight distances between strokes.
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const auto& pts = plan.strokes[i].points_m;
    for (std::size_t k = 1; k < pts.size(); ++k)
      path.down_m_ += std::hypot(pts[k][0] - pts[k - 1][0], pts[k][1] - pts[k - 1][1]);
    if (i > 0) {
      const auto& prev_end = plan.strokes[i - 1].points_m.back();
      path.up_m_ += std::hypot(pts.front()[0] - prev_end[0], pts.front()[1] - prev_end[1]);
    }
  }
  path.segments_ = std::move(pieces.segs);
  path.duration_s_ = *t;
  return path;
}

PathSample TimedPath::sample(double t) const noexcept {
  PathSample out;
  if (knots_.size() < 2) {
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
  const std::size_t last = knots_.size() - 2;  // the last interval
  if (cursor_ > last || knots_[cursor_].t_s > t) {
    // Jumped back: binary search for the last knot at or before t.
    std::size_t lo = 0, hi = last + 1;
    while (hi - lo > 1) {
      const std::size_t mid = (lo + hi) / 2;
      (knots_[mid].t_s <= t ? lo : hi) = mid;
    }
    cursor_ = lo;
  }
  while (cursor_ < last && knots_[cursor_ + 1].t_s <= t) ++cursor_;
  const Knot& k = knots_[cursor_];
  const double tau = t - k.t_s;
  const double s_m =
      std::min(knots_[cursor_ + 1].s_m, k.s_m + k.v_m_s * tau + 0.5 * k.accel * tau * tau);
  const double v = std::max(0.0, k.v_m_s + k.accel * tau);
  const Segment& seg = segments_[static_cast<std::size_t>(k.segment)];
  Vector3d tangent;
  seg.at(s_m - seg.s_start_m, out.p_m, tangent);
  out.v_m_s = tangent * v;
  out.pen_down = seg.pen_down();
  out.stroke = seg.stroke;
  out.segment = k.segment;
  return out;
}

}  // namespace sketchbot::motion
