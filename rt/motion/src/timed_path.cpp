#include "sketchbot/motion/timed_path.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

#include "sketchbot/kinematics/ik.hpp"
#include "timed_path_detail.hpp"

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
  const Result<double> t = detail::time_knots(pieces.segs, path.knots_, stop, motion, g);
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
