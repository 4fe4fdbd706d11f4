#include "sketchbot/vision/plan_output.hpp"

#include <algorithm>
#include <cstdio>

#include "svg_util.hpp"

namespace sketchbot::vision {

motion::Plan to_plan(const Prepared& p, const kinematics::TableRegion& region,
                     const std::string& image_name, int width_px, int height_px) {
  motion::Plan plan;
  plan.source = {image_name, width_px, height_px};
  plan.region_m =
      std::array<double, 4>{region.x_min_m, region.x_max_m, region.y_min_m, region.y_max_m};
  plan.strokes.reserve(p.strokes.size());
  for (const Polyline& l : p.strokes) {
    motion::Stroke s;
    s.closed = l.closed;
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
    std::snprintf(buf, sizeof buf, "<path id=\"stroke-%d\" d=\"", k);
    s += buf;
    for (std::size_t i = 0; i < st.points_m.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.3f %.3f", i == 0 ? "M" : (i == 1 ? "L" : " "),
                    X(st.points_m[i][0]), Y(st.points_m[i][1]));
      s += buf;
    }
    s += "\"/>\n";
  }
  s += "</g>\n</svg>\n";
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
  for (const motion::Segment& s : path.segments())
    if (s.kind == motion::SegmentKind::travel) e.pen_up_m += s.length_m;
  e.mean_draw_speed_m_s = e.draw_s > 0 ? e.pen_down_m / e.draw_s : 0;
  e.joint_limits = joint_limits;
  return e;
}

}  // namespace sketchbot::vision
