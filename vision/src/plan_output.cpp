#include "sketchbot/vision/plan_output.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "svg_util.hpp"

namespace sketchbot::vision {

motion::Plan to_plan(const Prepared& p, const kinematics::TableRegion& region,
                     const std::string& image_name, int width_px, int height_px) {
  motion::Plan plan;
  plan.source = {image_name, width_px, height_px, std::nullopt};
  plan.region_m =
      std::array<double, 4>{region.x_min_m, region.x_max_m, region.y_min_m, region.y_max_m};
  plan.strokes.reserve(p.strokes.size());
  for (const SvgPen& pen : p.pens) plan.pens.push_back({pen.name, pen.colour});
  for (std::size_t k = 0; k < p.strokes.size(); ++k) {
    const Polyline& l = p.strokes[k];
    motion::Stroke s;
    s.closed = l.closed;
    if (k < p.stroke_pen.size()) s.pen = p.stroke_pen[k];
    s.points_m.reserve(l.points.size());
    for (const cv::Point2d& q : l.points) s.points_m.push_back({q.x, q.y});
    plan.strokes.push_back(std::move(s));
  }
  return plan;
}

std::string plan_svg(const motion::Plan& plan, const kinematics::TableRegion& region,
                     const std::optional<cv::Point2d>& home_m, const std::string& title) {
  // Millimetres; SVG y runs down, table y up.
  const double w = (region.x_max_m - region.x_min_m) * 1e3;
  const double h = (region.y_max_m - region.y_min_m) * 1e3;
  auto X = [&](double x) { return (x - region.x_min_m) * 1e3; };
  auto Y = [&](double y) { return (region.y_max_m - y) * 1e3; };
  char buf[160];
  std::string s;
  // The view includes a margin, and the home when it lies outside the region, so the pen-up
  // move from there stays visible.
  double vx0 = 0, vy0 = 0, vx1 = w, vy1 = h;
  if (home_m) {
    vx0 = std::min(vx0, X(home_m->x));
    vx1 = std::max(vx1, X(home_m->x));
    vy0 = std::min(vy0, Y(home_m->y));
    vy1 = std::max(vy1, Y(home_m->y));
  }
  const double m = 2;
  svg::begin(s, vx0 - m, vy0 - m, vx1 - vx0 + 2 * m, vy1 - vy0 + 2 * m, title, w, h);
  s += "<g id=\"pen-up\" inkscape:groupmode=\"layer\" inkscape:label=\"pen-up\" fill=\"none\" "
       "stroke=\"#e04040\" stroke-width=\"0.15\" stroke-dasharray=\"0.8 0.6\">\n";
  std::optional<std::array<double, 2>> at;
  if (home_m) at = std::array<double, 2>{home_m->x, home_m->y};
  for (const motion::Stroke& st : plan.strokes) {
    if (at && !st.points_m.empty()) {
      std::snprintf(buf, sizeof buf, "<path d=\"M%.3f %.3fL%.3f %.3f\"/>\n", X((*at)[0]),
                    Y((*at)[1]), X(st.points_m.front()[0]), Y(st.points_m.front()[1]));
      s += buf;
    }
    if (!st.points_m.empty()) at = st.points_m.back();
  }
  s += "</g>\n";
  s += "<g id=\"pen-down\" inkscape:groupmode=\"layer\" inkscape:label=\"pen-down\" "
       "fill=\"none\" stroke=\"#000000\" stroke-width=\"0.35\" stroke-linecap=\"round\" "
       "stroke-linejoin=\"round\">\n";
  int k = 0;
  for (const motion::Stroke& st : plan.strokes) {
    ++k;
    std::snprintf(buf, sizeof buf, "<path id=\"stroke-%d\" ", k);
    s += buf;
    if (!plan.pens.empty()) {  // each pen in its colour
      const auto rgb = motion::parse_colour(
          plan.pens[static_cast<std::size_t>(std::clamp<int>(st.pen, 0, int(plan.pens.size()) - 1))]
              .colour);
      s += "stroke=\"" + motion::colour_hex(rgb.value_or(std::array<unsigned char, 3>{})) + "\" ";
    }
    s += "d=\"";
    for (std::size_t i = 0; i < st.points_m.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.3f %.3f", i == 0 ? "M" : (i == 1 ? "L" : " "),
                    X(st.points_m[i][0]), Y(st.points_m[i][1]));
      s += buf;
    }
    s += "\"/>\n";
  }
  s += "</g>\n";
  s += "<g id=\"retraced\" inkscape:groupmode=\"layer\" inkscape:label=\"retraced\" "
       "fill=\"none\" stroke=\"#e08000\" stroke-width=\"0.35\" stroke-linecap=\"round\" "
       "stroke-linejoin=\"round\">\n";
  const auto again = retraced_segments(plan);
  for (std::size_t n = 0; n < plan.strokes.size(); ++n) {
    const auto& pts = plan.strokes[n].points_m;
    for (std::size_t i = 0; i < again[n].size();) {
      if (!again[n][i]) {
        ++i;
        continue;
      }
      std::size_t j = i;
      while (j < again[n].size() && again[n][j]) ++j;
      s += "<path d=\"";
      for (std::size_t q = i; q <= j; ++q) {
        std::snprintf(buf, sizeof buf, "%s%.3f %.3f", q == i ? "M" : (q == i + 1 ? "L" : " "),
                      X(pts[q][0]), Y(pts[q][1]));
        s += buf;
      }
      s += "\"/>\n";
      i = j;
    }
  }
  s += "</g>\n</svg>\n";
  return s;
}

std::vector<std::vector<std::uint8_t>> retraced_segments(const motion::Plan& plan) {
  using Seg = std::array<double, 4>;
  std::vector<Seg> seen;
  std::vector<std::vector<std::uint8_t>> out(plan.strokes.size());
  // Each segment with its ends in a fixed order, so either direction gives the same key.
  auto key = [](const std::array<double, 2>& a, const std::array<double, 2>& b) {
    return a < b ? Seg{a[0], a[1], b[0], b[1]} : Seg{b[0], b[1], a[0], a[1]};
  };
  for (const motion::Stroke& st : plan.strokes)
    for (std::size_t i = 0; i + 1 < st.points_m.size(); ++i)
      seen.push_back(key(st.points_m[i], st.points_m[i + 1]));
  // A segment is retraced when an equal one comes earlier in plan order: the first occurrence
  // of each key is the first pass.
  std::vector<std::size_t> idx(seen.size());
  for (std::size_t i = 0; i < idx.size(); ++i) idx[i] = i;
  std::stable_sort(idx.begin(), idx.end(),
                   [&](std::size_t a, std::size_t b) { return seen[a] < seen[b]; });
  std::vector<std::uint8_t> again(seen.size(), 0);
  for (std::size_t i = 1; i < idx.size(); ++i)
    if (seen[idx[i]] == seen[idx[i - 1]]) again[idx[i]] = 1;
  std::size_t n = 0;
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const std::size_t segs =
        plan.strokes[k].points_m.size() > 0 ? plan.strokes[k].points_m.size() - 1 : 0;
    out[k].assign(again.begin() + static_cast<std::ptrdiff_t>(n),
                  again.begin() + static_cast<std::ptrdiff_t>(n + segs));
    n += segs;
  }
  return out;
}

double retraced_length_m(const motion::Plan& plan) {
  const auto again = retraced_segments(plan);
  double s = 0;
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const auto& p = plan.strokes[k].points_m;
    for (std::size_t i = 0; i < again[k].size(); ++i)
      if (again[k][i]) s += std::hypot(p[i + 1][0] - p[i][0], p[i + 1][1] - p[i][1]);
  }
  return s;
}

Result<motion::TimedPath> plan_path(const motion::Plan& plan, const config::MotionConfig& limits,
                                    const motion::PathGeometry* geometry, double lift_m) {
  return geometry ? motion::TimedPath::build(plan, limits, *geometry)
                  : motion::TimedPath::build_planar(plan, limits, lift_m);
}

TimeEstimate estimate_time(const motion::TimedPath& path, bool joint_limits) {
  TimeEstimate e;
  e.total_s = path.duration_s();
  for (const motion::Segment& s : path.segments()) {
    switch (s.kind) {
      case motion::SegmentKind::draw:
        e.draw_s += s.duration_s();
        break;
      case motion::SegmentKind::travel:
        e.travel_s += s.duration_s();
        break;
      case motion::SegmentKind::lift:
      case motion::SegmentKind::lower:
        e.lift_s += s.duration_s();
        break;
    }
  }
  e.strokes = path.stroke_count();
  e.pen_lifts = e.strokes > 0 ? e.strokes - 1 : 0;
  e.pen_down_m = path.pen_down_length_m();
  e.pen_up_m = path.pen_up_length_m();
  e.mean_draw_speed_m_s = e.draw_s > 0 ? e.pen_down_m / e.draw_s : 0;
  e.joint_limits = joint_limits;
  return e;
}

}  // namespace sketchbot::vision

namespace sketchbot::vision {

Result<double> retrace_break_even_m(const config::MotionConfig& limits,
                                    const motion::PathGeometry* geometry, double lift_m,
                                    const cv::Point2d& at) {
  using P = std::array<double, 2>;
  auto time_of = [&](const std::vector<std::vector<P>>& strokes) -> Result<double> {
    motion::Plan plan;
    for (const auto& pts : strokes) {
      motion::Stroke st;
      st.points_m = pts;
      plan.strokes.push_back(std::move(st));
    }
    auto path = plan_path(plan, limits, geometry, lift_m);
    if (!path) return Error{path.error()};
    return estimate_time(*path, geometry != nullptr).total_s;
  };
  // A 20 mm stroke with a spur of length L at right angles from its middle m: drawn out and
  // back in one stroke, or drawn out, the pen lifted at its end and lowered at m again.
  const double x = at.x - 0.010, y = at.y;
  const P a0{x, y}, m{x + 0.010, y}, a1{x + 0.020, y};
  auto cheaper_retraced = [&](double L) -> Result<bool> {
    const P e{m[0], y + L};
    auto retraced = time_of({{a0, m, e, m, a1}});
    auto lifted = time_of({{a0, m, e}, {m, a1}});
    if (!retraced || !lifted) return Error{!retraced ? retraced.error() : lifted.error()};
    return *retraced <= *lifted;
  };
  // The hop's cost is not linear in L (a short hop stays low): the longest L that still pays.
  for (double L = kMaxRetraceM; L >= 0.0005 - 1e-12; L -= 0.0005) {
    auto r = cheaper_retraced(L);
    if (!r) return Error{r.error()};
    if (*r) return L;
  }
  return 0.0;  // retracing never pays
}

}  // namespace sketchbot::vision
