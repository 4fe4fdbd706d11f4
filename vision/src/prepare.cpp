#include "sketchbot/vision/prepare.hpp"

#include "prepare_detail.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/cleanup.hpp"

namespace sketchbot::vision {

const char* to_string(TraceMode m) {
  return mode_row(m).word;
}

Result<> check(const PrepareOptions& o) {
  if (Result<> e = check(o.edges); !e) return e;
  if (Result<> e = check(o.ink); !e) return e;
  if (Result<> e = check(o.tone); !e) return e;
  if (Result<> e = check(o.lines); !e) return e;
  if (!(o.faces.min_size > 0) || o.faces.min_size > 1)
    return fail("the smallest face must be in (0, 1] of the picture");
  if (o.smooth_passes < 0 || o.smooth_passes > 20)
    return fail("smoothing passes must be in [0, 20]");
  if (!(o.simplify_m >= 0) || o.simplify_m > 0.01)
    return fail("the simplify tolerance must be in [0, 10] mm");
  if (!(o.min_length_m >= 0) || o.min_length_m > 0.1)
    return fail("the minimum length must be in [0, 100] mm");
  if (!(o.join_radius_m >= 0) || o.join_radius_m > 0.01)
    return fail("the join radius must be in [0, 10] mm");
  if (!(o.retrace_m >= 0) || o.retrace_m > 0.1)
    return fail("the retrace length must be in [0, 100] mm");
  if (o.two_opt_budget < 0) return fail("the 2-opt budget must be >= 0");
  const auto& r = o.region;
  if (!std::isfinite(r.x_min_m) || !std::isfinite(r.x_max_m) || !std::isfinite(r.y_min_m) ||
      !std::isfinite(r.y_max_m) || !(r.x_max_m > r.x_min_m) || !(r.y_max_m > r.y_min_m))
    return fail("the drawing region has zero or negative size");
  return ok();
}

double total_length(const Polylines& lines) {
  double s = 0;
  for (const Polyline& l : lines) s += l.length();
  return s;
}

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
double mapped_length(const Polylines& lines, const kinematics::ImageToTable& map) {
  double s = 0;
  for (const Polyline& l : lines) {
    for (std::size_t i = 1; i < l.points.size(); ++i) {
      const Eigen::Vector2d a = map.apply(l.points[i - 1].x, l.points[i - 1].y);
      const Eigen::Vector2d b = map.apply(l.points[i].x, l.points[i].y);
      s += (b - a).norm();
    }
  }
  return s;
}

}  // namespace

namespace {

// Cleaned up (image units mapped already): simplified, gaps bridged, near ends merged, short
// strokes dropped; the counts added to out's.
void clean_up(Prepared& out, Polylines& lines, const PrepareOptions& o) {
  if (o.simplify_m > 0) simplify(lines, o.simplify_m);
  out.bridged += bridge_gaps(lines, o.join_radius_m);
  out.merged += merge_near_ends(lines, o.join_radius_m, o.retrace_m);
  out.dropped += drop_short(lines, o.min_length_m);
}

// From the traced lines (image units) on: map, clean up, route, order. The first
// out.first_strokes lines (a portrait's features) are cleaned and ordered as a group of their
// own, drawn before the rest.
Result<> route(Prepared& out, Polylines lines, const PrepareOptions& o) {
  auto t0 = Clock::now();
  for (Polyline& l : lines) {
    for (cv::Point2d& p : l.points) {
      const Eigen::Vector2d q = out.map.apply(p.x, p.y);
      p = {q.x(), q.y()};
    }
  }
  out.ms.map_ms = ms_since(t0);

  t0 = Clock::now();
  const auto first = static_cast<std::ptrdiff_t>(
      std::clamp<std::size_t>(static_cast<std::size_t>(out.first_strokes), 0, lines.size()));
  Polylines head(std::make_move_iterator(lines.begin()),
                 std::make_move_iterator(lines.begin() + first));
  lines.erase(lines.begin(), lines.begin() + first);
  clean_up(out, head, o);
  clean_up(out, lines, o);
  out.ms.cleanup_ms = ms_since(t0);
  if (head.empty() && lines.empty()) {
    return fail("nothing left to draw: every stroke is shorter than the minimum length");
  }

  t0 = Clock::now();
  OrderOptions oo;
  oo.method = o.order;
  oo.home = out.home_m;
  oo.seams = o.seams;
  oo.two_opt_budget = o.two_opt_budget;
  oo.join_radius = o.join_radius_m;
  if (!head.empty()) {
    const OrderStats a = order_strokes(head, oo);
    oo.home = head.back().points.back();
    const OrderStats b = lines.empty() ? OrderStats{} : order_strokes(lines, oo);
    out.order = b;
    out.order.travel_given += a.travel_given;
    out.order.travel_greedy += a.travel_greedy;
    out.order.travel_final += a.travel_final;
    out.order.evaluations += a.evaluations;
    out.order.passes = std::max(a.passes, b.passes);
    out.order.budget_spent = a.budget_spent || b.budget_spent;
    out.order.joins += a.joins;
    out.first_strokes = static_cast<int>(head.size());
    head.insert(head.end(), std::make_move_iterator(lines.begin()),
                std::make_move_iterator(lines.end()));
    lines = std::move(head);
  } else {
    out.first_strokes = 0;
    out.order = order_strokes(lines, oo);
  }
  out.ms.order_ms = ms_since(t0);
  out.strokes = std::move(lines);
  return ok();
}

}  // namespace

namespace {

// The hair's lines are drawn on faces whose eyes are at least this many pens apart (4.5 mm for
// a 0.5 mm pen): on smaller heads they crowd the face (from 6 pens, our finder read 0.02-0.03
// fewer of the 27 photos' faces in their drawings, docs/portraits.md).
constexpr double kHairPens = 9;

// The features traced on the picture rather than drawn from the landmarks: the glasses (full
// detail), returned, and the hair (the hairline, and at full detail the head's outline), into
// `hair`; from the source where it has more pixels than the picture (a thin frame is lost in
// scaling), then in the picture's pixels. A small face keeps its landmarks' outlines only.
Polylines traced_features(const cv::Mat& gray, const PrepareOptions& o, double pen_px,
                          Prepared& out, Polylines& hair) {
  Polylines features;
  if (o.feature_detail == FeatureDetail::least) return features;
  const bool finer = !o.face_source.empty() && o.face_source.cols > gray.cols;
  const double s = finer ? static_cast<double>(gray.cols) / o.face_source.cols : 1.0;
  const cv::Mat& picture = finer ? o.face_source : gray;
  auto add = [&](Polylines g, bool is_hair) {
    for (Polyline& l : g) {
      for (cv::Point2d& q : l.points) q *= s;
      out.features.length_px += l.length();
    }
    out.features.lines += static_cast<int>(g.size());
    if (is_hair) out.features.hair_lines += static_cast<int>(g.size());
    Polylines& to = is_hair ? hair : features;
    to.insert(to.end(), std::make_move_iterator(g.begin()), std::make_move_iterator(g.end()));
  };
  const bool full = o.feature_detail == FeatureDetail::full;
  for (const Face& f : out.faces) {
    if (f.eye_distance_px() < 6 * pen_px) continue;
    const Face here = finer ? f.mapped(1 / s) : f;
    if (o.hair && f.eye_distance_px() >= kHairPens * pen_px) {
      HairLines h = hair_lines(picture, here);
      if (!h.hairline.empty() || (full && !h.outline.empty())) ++out.features.hair;
      add(std::move(h.hairline), true);
      if (full) add(std::move(h.outline), true);
    }
    if (!full) continue;
    Polylines g = glasses_lines(picture, here);
    if (g.empty()) continue;
    ++out.features.glasses;
    add(std::move(g), false);
  }
  return features;
}

// Tone and portrait: the salient lines (portrait), then the hatching, faces given more of both.
Result<Polylines> toned_lines(const cv::Mat& gray, const PrepareOptions& o, Prepared& out,
                              Clock::time_point t0) {
  Polylines lines;
  const double m_per_px = std::sqrt(out.map.scale_x() * out.map.scale_y());
  const cv::Mat flow = tangent_flow(gray, o.tone.flow_sigma_m / m_per_px);
  const std::vector<cv::Rect> boxes = out.face_boxes();
  out.ms.edges_ms = ms_since(t0);
  t0 = Clock::now();
  // A portrait's features first: the salient lines and the hatching keep off them.
  const double pen_px = o.tone.pen_width_m / m_per_px;
  Polylines features, hair;
  if (out.mode == TraceMode::portrait && o.features) {
    features = feature_lines(out.faces, pen_px, &out.features, o.feature_detail);
    Polylines more = traced_features(gray, o, pen_px, out, hair);
    features.insert(features.end(), std::make_move_iterator(more.begin()),
                    std::make_move_iterator(more.end()));
  }
  // The hatching keeps a pen's width of paper on each side of a feature line (not of the
  // hair's lines: the hair is hatched up to them); a salient line goes only where it would
  // touch a feature or the hair (a second eye outline), so that the glasses' frames beside
  // the features stay.
  const auto off_features = [&](Polylines l, const Polylines& keep, double margin_pens) {
    return keep_off(l, keep, margin_pens * pen_px, gray.size(), 2 * pen_px);
  };
  Polylines first = features;  // what is drawn first: the features, then the hair
  first.insert(first.end(), hair.begin(), hair.end());
  if (out.mode == TraceMode::portrait && o.salient) {
    cv::Mat mask;
    lines = off_features(salient_lines(gray, m_per_px, o.lines, boxes, flow, &mask), first, 1);
    out.salient_lines = static_cast<int>(lines.size());
    out.salient_length_m = total_length(lines) * m_per_px;
    out.edges.mask = mask;
    out.edges.pixels = cv::countNonZero(mask);
  }
  Polylines hatch =
      off_features(hatch_tone(gray, m_per_px, o.tone, &out.tone, flow, boxes), features, 2);
  out.hatch_length_m = (features.empty() ? out.tone.length_px : total_length(hatch)) * m_per_px;
  lines.insert(lines.end(), std::make_move_iterator(hatch.begin()),
               std::make_move_iterator(hatch.end()));
  out.first_strokes = static_cast<int>(first.size());
  lines.insert(lines.begin(), std::make_move_iterator(first.begin()),
               std::make_move_iterator(first.end()));
  if (lines.empty()) return fail("nothing to draw: the picture is lighter than the lightest tone");
  out.traced = static_cast<int>(lines.size());
  out.ms.trace_ms = ms_since(t0);
  out.edge_length_m = mapped_length(lines, out.map);
  return lines;
}

// Traced lines (ink or edges): counted, smoothed (not the paper's border following), and
// measured against their unsmoothed skeleton.
Polylines finish_traced(Polylines lines, const cv::Mat& mask, const PrepareOptions& o,
                        Prepared& out, Clock::time_point t0) {
  Polylines skeleton;
  out.traced = static_cast<int>(lines.size());
  if (out.mode != TraceMode::border) {
    skeleton = lines;
    smooth(lines, o.smooth_passes);
  }
  out.ms.trace_ms = ms_since(t0);
  if (out.mode == TraceMode::border) skeleton = trace_centerline(mask);  // untimed
  out.edge_length_m = mapped_length(skeleton, out.map);
  return lines;
}

// Ink wider than two pens: filled with lines ¾ of a pen apart (they overlap), along the
// picture's edges, and outlined half a pen inside its edge; the centreline through it stays
// (it lies in the fill).
Polylines fill_wide_ink(const cv::Mat& gray, const PrepareOptions& o, Prepared& out) {
  const double m_per_px = std::sqrt(out.map.scale_x() * out.map.scale_y());
  const double pen_px = o.tone.pen_width_m / m_per_px;
  const int r = std::max(1, static_cast<int>(std::lround(pen_px)));
  cv::Mat wide;
  cv::morphologyEx(out.ink->mask, wide, cv::MORPH_OPEN,
                   cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * r + 1, 2 * r + 1}));
  const int h = std::max(0, static_cast<int>(std::lround(0.5 * pen_px)));
  if (h > 0)
    cv::erode(wide, wide, cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * h + 1, 2 * h + 1}));
  Polylines fill = fill_area(wide, std::max(1.0, 0.75 * pen_px),
                             tangent_flow(gray, o.tone.flow_sigma_m / m_per_px));
  Polylines outline = trace_border(wide);
  fill.insert(fill.end(), outline.begin(), outline.end());
  out.fill_length_m = total_length(fill) * m_per_px;
  return fill;
}

// Ink: the dark strokes thinned to their centreline, each ink line once (and wide ink filled).
Result<Polylines> ink_lines(const cv::Mat& gray, const PrepareOptions& o, Prepared& out,
                            Clock::time_point t0) {
  if (cv::countNonZero(out.ink->mask) == 0)
    return fail("no ink found (threshold " + std::to_string(out.ink->threshold) + ")");
  out.ms.edges_ms = ms_since(t0);
  t0 = Clock::now();
  cv::Mat thinned = out.ink->mask.clone();
  thin_edges(thinned, true);
  out.ink_width_px = ink_width_px(out.ink->mask, thinned);
  // Spurs up to the line's width: thinning leaves them at a thick line's corners and ends.
  const int spur = std::clamp(static_cast<int>(std::lround(out.ink_width_px)), 2, 10);
  Polylines lines = trace_centerline(thinned, &out.trace, spur, true);
  straighten_ends(lines, out.ink_width_px);
  for (Polyline& l : lines)  // a straightened end stays in the image
    for (cv::Point2d& q : l.points)
      q = {std::clamp(q.x, 0.0, static_cast<double>(gray.cols)),
           std::clamp(q.y, 0.0, static_cast<double>(gray.rows))};
  out.edges.mask = out.trace.skeleton;
  out.edges.pixels = out.trace.skeleton_pixels;
  if (out.filled) {
    Polylines fill = fill_wide_ink(gray, o, out);
    lines.insert(lines.end(), std::make_move_iterator(fill.begin()),
                 std::make_move_iterator(fill.end()));
  }
  return finish_traced(std::move(lines), out.edges.mask, o, out, t0);
}

// Centerline and border: the Canny edges, each once or followed around (the paper's method).
Result<Polylines> edge_lines(const cv::Mat& gray, const PrepareOptions& o, Prepared& out,
                             Clock::time_point t0) {
  out.edges = detect_edges(gray, o.edges);
  out.ms.edges_ms = ms_since(t0);
  if (out.edges.pixels == 0) {
    return fail("no edges found (Canny thresholds " +
                std::to_string(static_cast<int>(out.edges.low)) + "/" +
                std::to_string(static_cast<int>(out.edges.high)) + ")");
  }
  t0 = Clock::now();
  Polylines lines = out.mode == TraceMode::border ? trace_border(out.edges.mask)
                                                  : trace_centerline(out.edges.mask, &out.trace);
  return finish_traced(std::move(lines), out.edges.mask, o, out, t0);
}

// The table of modes. A new mode is a TraceMode, a row here and its lines function.
constexpr ModeRow kModes[] = {
    {TraceMode::automatic, "auto",
     "picks ink for line art (bold line art filled, see --fill), portrait for a photo with a "
     "face, else centerline, and says why",
     true, nullptr},
    {TraceMode::ink, "ink", "the centreline of the dark lines, each once (line art, text)", true,
     &ink_lines},
    {TraceMode::centerline, "centerline", "each Canny edge once (photos)", true, &edge_lines},
    {TraceMode::border, "border", "the paper's border following", true, &edge_lines},
    {TraceMode::tone, "tone", "the picture's tone as hatching", true, &toned_lines},
    {TraceMode::portrait, "portrait",
     "its salient lines, then the tone, faces first (found with opencv-data's cascades, or "
     "$SKETCHBOT_CASCADES; without a face, tone)",
     true, &toned_lines},
    {TraceMode::svg, "svg", "not traced: the lines of an SVG drawing, as given", false, nullptr},
};

}  // namespace

std::span<const ModeRow> modes() {
  return kModes;
}

const ModeRow& mode_row(TraceMode m) {
  for (const ModeRow& r : kModes)
    if (r.mode == m) return r;
  return kModes[0];  // unreachable: every TraceMode has a row (prepare_test walks them)
}

std::optional<TraceMode> mode_from_word(std::string_view word) {
  for (const ModeRow& r : kModes)
    if (r.chosen_by_word && word == r.word) return r.mode;
  return std::nullopt;
}

std::string mode_words(std::string_view sep, std::string_view last) {
  std::vector<std::string_view> w;
  for (const ModeRow& r : kModes)
    if (r.chosen_by_word) w.emplace_back(r.word);
  std::string s;
  for (std::size_t i = 0; i < w.size(); ++i) {
    if (i > 0) s += i + 1 == w.size() ? last : sep;
    s += w[i];
  }
  return s;
}

Result<Prepared> prepare(const cv::Mat& gray, const PrepareOptions& o) {
  if (gray.empty() || gray.type() != CV_8UC1) {
    return fail("an empty image, or not 8-bit grayscale");
  }
  if (Result<> e = check(o); !e) return Error{e.error()};
  Prepared out;
  const kinematics::ImageBox box{0, static_cast<double>(gray.cols), 0,
                                 static_cast<double>(gray.rows)};
  auto map = kinematics::ImageToTable::make(box, o.region, o.fit, o.v_to_y);
  if (!map) return fail("image to table map: " + map.error());
  out.map = *map;
  out.home_m = o.home_m.value_or(cv::Point2d(o.region.x_min_m, o.region.y_min_m));
  const auto t0 = Clock::now();
  if (Result<> c = choose_mode(gray, o, out); !c) return Error{c.error()};
  const ModeRow& row = mode_row(out.mode);
  if (row.lines == nullptr) return fail(std::string("mode ") + row.word + " traces no picture");
  auto lines = row.lines(gray, o, out, t0);
  if (!lines) return Error{lines.error()};
  if (Result<> r = route(out, std::move(*lines), o); !r) return Error{r.error()};
  return out;
}

Result<Prepared> prepare_lines(Polylines lines, const kinematics::ImageToTable& map,
                               const PrepareOptions& o) {
  if (Result<> e = check(o); !e) return Error{e.error()};
  Prepared out;
  out.mode = TraceMode::svg;  // not traced: given
  out.map = map;
  out.home_m = o.home_m.value_or(cv::Point2d(o.region.x_min_m, o.region.y_min_m));
  out.traced = static_cast<int>(lines.size());
  out.edge_length_m = mapped_length(lines, map);
  if (Result<> r = route(out, std::move(lines), o); !r) return Error{r.error()};
  return out;
}

}  // namespace sketchbot::vision

namespace sketchbot::vision {

Result<Prepared> prepare_pen_lines(const Polylines& lines, const std::vector<SvgPen>& pens,
                                   const std::vector<int>& line_pen,
                                   const kinematics::ImageToTable& map, const PrepareOptions& o) {
  if (pens.size() < 2 || line_pen.size() != lines.size()) return prepare_lines(lines, map, o);
  if (Result<> e = check(o); !e) return Error{e.error()};
  Prepared out;
  out.mode = TraceMode::svg;
  out.map = map;
  out.home_m = o.home_m.value_or(cv::Point2d(o.region.x_min_m, o.region.y_min_m));
  PrepareOptions po = o;
  po.home_m = out.home_m;
  for (std::size_t pen = 0; pen < pens.size(); ++pen) {
    Polylines mine;
    for (std::size_t i = 0; i < lines.size(); ++i)
      if (line_pen[i] == static_cast<int>(pen)) mine.push_back(lines[i]);
    if (mine.empty()) continue;
    const int given = static_cast<int>(mine.size());
    const double length = mapped_length(mine, map);
    auto part = prepare_lines(std::move(mine), map, po);
    if (!part) {
      out.dropped += given;  // every line of this pen too short: no pen change for it
      continue;
    }
    const int index = static_cast<int>(out.pens.size());
    out.pens.push_back(pens[pen]);
    for (Polyline& l : part->strokes) {
      out.strokes.push_back(std::move(l));
      out.stroke_pen.push_back(index);
    }
    po.home_m = out.strokes.back().points.back();
    out.traced += part->traced;
    out.edge_length_m += length;
    out.bridged += part->bridged;
    out.merged += part->merged;
    out.dropped += part->dropped;
    OrderStats& a = out.order;
    const OrderStats& b = part->order;
    a.travel_given += b.travel_given;
    a.travel_greedy += b.travel_greedy;
    a.travel_final += b.travel_final;
    a.evaluations += b.evaluations;
    a.passes = std::max(a.passes, b.passes);
    a.budget_spent = a.budget_spent || b.budget_spent;
    a.joins += b.joins;
    out.ms.map_ms += part->ms.map_ms;
    out.ms.cleanup_ms += part->ms.cleanup_ms;
    out.ms.order_ms += part->ms.order_ms;
  }
  if (out.strokes.empty())
    return fail("nothing left to draw: every stroke is shorter than the minimum length");
  if (out.pens.size() < 2) {
    out.pens.clear();
    out.stroke_pen.clear();
  }
  return out;
}

}  // namespace sketchbot::vision
