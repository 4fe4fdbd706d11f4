#include "sketchbot/vision/run_report.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "codecs.hpp"
#include "sketchbot/motion/log_format.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/vision/plan_output.hpp"
#include "svg_util.hpp"

namespace sketchbot::vision {

std::array<double, 4> plan_region(const motion::Plan& plan) {
  if (plan.region_m) return *plan.region_m;
  double x0 = 1e9, x1 = -1e9, y0 = 1e9, y1 = -1e9;
  for (const auto& s : plan.strokes)
    for (const auto& p : s.points_m) {
      x0 = std::min(x0, p[0]);
      x1 = std::max(x1, p[0]);
      y0 = std::min(y0, p[1]);
      y1 = std::max(y1, p[1]);
    }
  if (x0 > x1) return {0, 0.1, 0, 0.1};
  return {x0 - 0.005, x1 + 0.005, y0 - 0.005, y1 + 0.005};
}

RunReport merge_run_reports(const std::vector<RunReport>& runs) {
  if (runs.empty()) return {};
  RunReport m = runs.front();
  if (runs.size() == 1) return m;
  auto min_nan = [](double a, double b) {
    return std::isnan(a) ? b : std::isnan(b) ? a : std::min(a, b);
  };
  // Pooled sums of the first, then each further run added.
  auto n_of = [](const RunReport& r) { return static_cast<double>(r.error.samples); };
  std::array<double, 3> sum{}, sum_sq{};
  double sum_sq_xy = 0, dev_sq = 0;
  auto add_sums = [&](const RunReport& r) {
    const double n = n_of(r);
    for (std::size_t k = 0; k < 3; ++k) {
      sum[k] += r.error.mean[k] * n;
      sum_sq[k] += r.error.mse[k] * n;
    }
    sum_sq_xy += r.error.rms_xy * r.error.rms_xy * n;
    dev_sq += r.deviation_rms_m * r.deviation_rms_m * n;
  };
  add_sums(m);
  for (std::size_t i = 1; i < runs.size(); ++i) {
    const RunReport& r = runs[i];
    add_sums(r);
    m.log_file += " + " + r.log_file;
    m.rows += r.rows;
    m.controller_time_s += r.controller_time_s;
    m.approach_s += r.approach_s;
    m.draw_s += r.draw_s;
    m.return_s += r.return_s;
    m.stop_s += r.stop_s;
    m.paused_s += r.paused_s;
    m.change_s += r.change_s;
    m.final_phase = r.final_phase;
    m.has_cycles = m.has_cycles && r.has_cycles;
    m.log_gaps += r.log_gaps;
    m.log_missing_cycles += r.log_missing_cycles;
    m.executed_down_m += r.executed_down_m;
    m.executed_up_m += r.executed_up_m;
    m.executed.insert(m.executed.end(), r.executed.begin(), r.executed.end());
    m.executed_stroke.insert(m.executed_stroke.end(), r.executed_stroke.begin(),
                             r.executed_stroke.end());
    m.executed_up.insert(m.executed_up.end(), r.executed_up.begin(), r.executed_up.end());
    m.error.samples += r.error.samples;
    for (std::size_t k = 0; k < 3; ++k)
      m.error.max_abs[k] = std::max(m.error.max_abs[k], r.error.max_abs[k]);
    m.error.max_xy = std::max(m.error.max_xy, r.error.max_xy);
    m.deviation_max_m = std::max(m.deviation_max_m, r.deviation_max_m);
    m.stroke_seen.resize(std::max(m.stroke_seen.size(), r.stroke_seen.size()), 0);
    for (std::size_t k = 0; k < r.stroke_seen.size(); ++k) m.stroke_seen[k] |= r.stroke_seen[k];
    MotionFigures& f = m.motion;
    f.hops += r.motion.hops;
    f.hops_s += r.motion.hops_s;
    f.pen_down_s += r.motion.pen_down_s;
    f.reference_off_plan_max_m =
        std::max(f.reference_off_plan_max_m, r.motion.reference_off_plan_max_m);
    f.lowest_up_m = min_nan(f.lowest_up_m, r.motion.lowest_up_m);
    f.lowest_up_full_m = min_nan(f.lowest_up_full_m, r.motion.lowest_up_full_m);
  }
  m.strokes_started = 0;
  for (std::uint8_t s : m.stroke_seen) m.strokes_started += s;
  const double n = static_cast<double>(m.error.samples);
  if (n > 0) {
    for (std::size_t k = 0; k < 3; ++k) {
      m.error.mean[k] = sum[k] / n;
      m.error.mse[k] = sum_sq[k] / n;
      m.error.variance[k] = std::max(0.0, m.error.mse[k] - m.error.mean[k] * m.error.mean[k]);
    }
    m.error.rms_xy = std::sqrt(sum_sq_xy / n);
    m.deviation_rms_m = std::sqrt(dev_sq / n);
  }
  return m;
}

namespace {
// The runs of retraced segments as polylines.
std::vector<std::vector<std::array<double, 2>>> retraced_pieces(const motion::Plan& plan) {
  std::vector<std::vector<std::array<double, 2>>> out;
  const auto again = retraced_segments(plan);
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    const auto& pts = plan.strokes[k].points_m;
    for (std::size_t i = 0; i < again[k].size(); ++i) {
      if (!again[k][i]) continue;
      if (i == 0 || !again[k][i - 1]) out.push_back({pts[i]});
      out.back().push_back(pts[i + 1]);
    }
  }
  return out;
}
}  // namespace

namespace {

// The colour a stroke's pen draws in (black for a plan of one pen), and its planned line's
// lighter tint.
std::array<unsigned char, 3> pen_rgb(const motion::Plan& plan, int stroke) {
  if (plan.pens.empty() || stroke < 0 || static_cast<std::size_t>(stroke) >= plan.strokes.size())
    return {0, 0, 0};
  const int pen = plan.strokes[static_cast<std::size_t>(stroke)].pen;
  return motion::parse_colour(plan.pens[static_cast<std::size_t>(pen)].colour)
      .value_or(std::array<unsigned char, 3>{0, 0, 0});
}
std::array<unsigned char, 3> tint(std::array<unsigned char, 3> c) {
  for (unsigned char& v : c) v = static_cast<unsigned char>(v + (255 - v) * 0.6);
  return c;
}

}  // namespace

std::string overlay_svg(const motion::Plan& plan, const RunReport& run, const std::string& title) {
  const auto reg = plan_region(plan);
  const double w = (reg[1] - reg[0]) * 1e3, h = (reg[3] - reg[2]) * 1e3, m = 3;
  auto X = [&](double x) { return (x - reg[0]) * 1e3; };
  auto Y = [&](double y) { return (reg[3] - y) * 1e3; };
  char buf[200];
  std::string s;
  svg::begin(s, -m, -m, w + 2 * m, h + 2 * m, title, w, h);
  auto path = [&](const std::vector<std::array<double, 2>>& pts) {
    std::string d = "<path d=\"";
    for (std::size_t i = 0; i < pts.size(); ++i) {
      std::snprintf(buf, sizeof buf, "%s%.3f %.3f", i == 0 ? "M" : (i == 1 ? "L" : " "),
                    X(pts[i][0]), Y(pts[i][1]));
      d += buf;
    }
    return d + "\"/>\n";
  };
  s += "<g id=\"planned\" inkscape:groupmode=\"layer\" inkscape:label=\"planned\" fill=\"none\" "
       "stroke=\"#7fb2e5\" stroke-width=\"0.9\" stroke-linecap=\"round\" "
       "stroke-linejoin=\"round\">\n";
  for (std::size_t k = 0; k < plan.strokes.size(); ++k) {
    std::string p = path(plan.strokes[k].points_m);
    if (!plan.pens.empty())  // each pen's strokes in a tint of its colour
      p.insert(6,
               "stroke=\"" + motion::colour_hex(tint(pen_rgb(plan, static_cast<int>(k)))) + "\" ");
    s += p;
  }
  s += "</g>\n<g id=\"planned-retraced\" inkscape:groupmode=\"layer\" "
       "inkscape:label=\"planned, drawn a second time\" fill=\"none\" stroke=\"#f0a040\" "
       "stroke-width=\"0.9\" stroke-linecap=\"round\">\n";
  for (const auto& seg : retraced_pieces(plan)) s += path(seg);
  s += "</g>\n<g id=\"executed-pen-up\" inkscape:groupmode=\"layer\" "
       "inkscape:label=\"executed pen-up\" fill=\"none\" stroke=\"#e08080\" stroke-width=\"0.15\" "
       "stroke-dasharray=\"0.8 0.6\">\n";
  for (const auto& l : run.executed_up) s += path(l);
  s += "</g>\n<g id=\"executed-pen-down\" inkscape:groupmode=\"layer\" "
       "inkscape:label=\"executed pen-down\" fill=\"none\" stroke=\"#000000\" "
       "stroke-width=\"0.2\">\n";
  for (std::size_t k = 0; k < run.executed.size(); ++k) {
    std::string p = path(run.executed[k]);
    if (!plan.pens.empty() && k < run.executed_stroke.size())
      p.insert(6, "stroke=\"" + motion::colour_hex(pen_rgb(plan, run.executed_stroke[k])) + "\" ");
    s += p;
  }
  s += "</g>\n</svg>\n";
  return s;
}

std::string overlay_png(const motion::Plan& plan, const RunReport& run, double px_per_mm) {
  const auto reg = plan_region(plan);
  const double margin_mm = 4, legend_mm = 8;
  const int W = static_cast<int>(std::ceil(((reg[1] - reg[0]) * 1e3 + 2 * margin_mm) * px_per_mm));
  const int H = static_cast<int>(
      std::ceil(((reg[3] - reg[2]) * 1e3 + 2 * margin_mm + legend_mm) * px_per_mm));
  cv::Mat img(H, W, CV_8UC3, cv::Scalar(255, 255, 255));
  constexpr int kShift = 3;
  auto P = [&](double x, double y) {
    const double u = ((x - reg[0]) * 1e3 + margin_mm) * px_per_mm;
    const double v = ((reg[3] - y) * 1e3 + margin_mm) * px_per_mm;
    return cv::Point(static_cast<int>(std::lround(u * (1 << kShift))),
                     static_cast<int>(std::lround(v * (1 << kShift))));
  };
  auto poly = [&](const std::vector<std::array<double, 2>>& pts, cv::Scalar colour, int thick) {
    std::vector<cv::Point> q;
    q.reserve(pts.size());
    for (const auto& p : pts) q.push_back(P(p[0], p[1]));
    if (q.size() >= 2) cv::polylines(img, q, false, colour, thick, cv::LINE_AA, kShift);
  };
  cv::rectangle(img, P(reg[0], reg[3]), P(reg[1], reg[2]), cv::Scalar(190, 190, 190), 1,
                cv::LINE_AA, kShift);
  const int wide = std::max(2, static_cast<int>(std::lround(0.9 * px_per_mm)));
  const auto bgr = [](const std::array<unsigned char, 3>& c) {
    return cv::Scalar(c[2], c[1], c[0]);
  };
  for (std::size_t k = 0; k < plan.strokes.size(); ++k)
    poly(plan.strokes[k].points_m,
         plan.pens.empty() ? cv::Scalar(229, 178, 127)
                           : bgr(tint(pen_rgb(plan, static_cast<int>(k)))),
         wide);
  for (const auto& seg : retraced_pieces(plan)) poly(seg, cv::Scalar(64, 160, 240), wide);
  for (const auto& l : run.executed_up) poly(l, cv::Scalar(128, 128, 224), 1);
  for (std::size_t k = 0; k < run.executed.size(); ++k)
    poly(run.executed[k],
         k < run.executed_stroke.size() ? bgr(pen_rgb(plan, run.executed_stroke[k]))
                                        : cv::Scalar(0, 0, 0),
         1);
  // Legend along the bottom.
  const int y = H - static_cast<int>(legend_mm * px_per_mm / 2);
  const int x0 = static_cast<int>(margin_mm * px_per_mm);
  const double fs = 0.4 * px_per_mm / 8;
  cv::line(img, {x0, y}, {x0 + 30, y}, cv::Scalar(229, 178, 127), wide, cv::LINE_AA);
  cv::putText(img, "planned", {x0 + 36, y + 5}, cv::FONT_HERSHEY_SIMPLEX, fs, cv::Scalar(0, 0, 0),
              1, cv::LINE_AA);
  cv::line(img, {x0 + 130, y}, {x0 + 160, y}, cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::putText(img, "executed (pen down)", {x0 + 166, y + 5}, cv::FONT_HERSHEY_SIMPLEX, fs,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::line(img, {x0 + 340, y}, {x0 + 370, y}, cv::Scalar(128, 128, 224), 1, cv::LINE_AA);
  cv::putText(img, "executed (pen up)", {x0 + 376, y + 5}, cv::FONT_HERSHEY_SIMPLEX, fs,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::line(img, {x0 + 540, y}, {x0 + 570, y}, cv::Scalar(64, 160, 240), wide, cv::LINE_AA);
  cv::putText(img, "planned, drawn again", {x0 + 576, y + 5}, cv::FONT_HERSHEY_SIMPLEX, fs,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  return codecs::encode_png(img);
}

}  // namespace sketchbot::vision
