// sketch-plan's statistics: for programs (JSON, the --stats file) and for people (the lines it
// prints). plan_job.hpp; the keys are in docs/sketch-plan.md.
#include <cmath>

#include "plan_report_faces.hpp"
#include "sketchbot/core/appendf.hpp"
#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/vision/plan_job.hpp"

namespace sketchbot::vision {

namespace {

bool toned(TraceMode m) {
  return m == TraceMode::tone || m == TraceMode::portrait;
}
bool auto_canny(const PlanRequest& r) {
  return r.prep.edges.high <= 0;
}

// ---- JSON

// The input, the options as used, and the mode chosen.
void json_request(JsonWriter& j, const PlanRequest& r, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  const PrepareOptions& po = res.tg.po;
  const LoadedImage& img = res.in.img;
  j.key("image").begin_object().field("path", r.image).field("width_px", img.source_width);
  j.field("height_px", img.source_height).field("used_width_px", img.gray.cols);
  j.field("used_height_px", img.gray.rows).end_object();
  j.newline().key("config");
  if (r.robot) {
    j.value(r.robot->name);
  } else {
    j.null();
  }
  j.newline().key("options").begin_object();
  j.field("mode", to_string(po.mode)).field("order", to_string(po.order));
  j.field("seams", po.seams).field_fixed("blur_sigma_px", po.edges.blur_sigma_px, 3);
  j.field("canny_auto", auto_canny(r)).field("smooth_passes", po.smooth_passes);
  j.field_fixed("simplify_mm", po.simplify_m * 1e3, 4);
  j.field_fixed("min_length_mm", po.min_length_m * 1e3, 4);
  j.field_fixed("join_mm", po.join_radius_m * 1e3, 4);
  j.field_fixed("retrace_mm", po.retrace_m * 1e3, 4);
  j.field("fit", po.fit == kinematics::FitMode::fit ? "fit" : "stretch");
  j.key("region_mm").begin_array();
  for (double v : {po.region.x_min_m, po.region.x_max_m, po.region.y_min_m, po.region.y_max_m}) {
    j.fixed(v * 1e3, 3);
  }
  j.end_array().key("home_mm").begin_array().fixed(p.home_m.x * 1e3, 3);
  j.fixed(p.home_m.y * 1e3, 3).end_array().end_object();
  j.newline().field("mode_chosen", to_string(p.mode)).field("mode_reason", p.mode_reason);
  if (res.drawing) {
    const SvgDrawing& d = *res.drawing;
    j.newline().key("svg").begin_object().field("shapes", d.shapes).key("page").begin_array();
    for (double v : {d.page.x, d.page.y, d.page.w, d.page.h}) j.fixed(v, 4);
    j.end_array().field_fixed("mm_per_unit", d.page.mm_per_unit, 6);
    j.field_fixed("flatten_mm", r.flatten_mm, 4).field("actual_size", r.actual_size);
    j.key("notes").begin_array();
    for (const auto& n : d.notes) j.value(n);
    j.end_array().end_object();
  }
}

// The lines: the ink or the edges they cover, the strokes, the lengths, the order.
void json_lines(JsonWriter& j, const PlanResult& res) {
  const PlanRun& run = res.main;
  const Prepared& p = run.prep;
  const TimeEstimate& e = run.time;
  j.newline().key("ink");
  if (p.ink) {
    const Ink& k = *p.ink;
    j.begin_object().field("threshold", k.threshold).field("paper_px", k.background_px);
    j.field_fixed("fraction", k.ink_fraction, 5).field_fixed("contrast", k.contrast, 2);
    j.field("wide_px", k.wide_px).field_fixed("wide_share", k.wide_share, 5);
    j.field_fixed("width_px", p.ink_width_px, 2).field("filled", p.filled);
    j.field_fixed("fill_mm", p.fill_length_m * 1e3, 2).end_object();
  } else {
    j.null();
  }
  j.newline().key("edges").begin_object();
  j.field("reference", p.mode == TraceMode::ink   ? "ink skeleton"
                       : p.mode == TraceMode::svg ? "svg lines"
                                                  : "canny edges");
  j.field_fixed("canny_low", p.edges.low, 2).field_fixed("canny_high", p.edges.high, 2);
  j.field("pixels", p.edges.pixels).field("skeleton_pixels", p.trace.skeleton_pixels);
  j.field("isolated_pixels", p.trace.isolated_pixels);
  j.field_fixed("length_mm", p.edge_length_m * 1e3, 3).key("coverage");
  if (res.drawing) {
    j.null();
  } else {
    j.value(run.coverage);
  }
  j.end_object();
  j.newline().field("strokes", e.strokes).field("closed_strokes", run.closed);
  j.field("points", run.points).field("traced", p.traced).field("merged", p.merged);
  j.field("dropped", p.dropped).field("joined", p.order.joins);
  j.newline().field_fixed("pen_down_mm", e.pen_down_m * 1e3, 3);
  j.field_fixed("retraced_mm", run.retraced_m * 1e3, 3);
  j.field_fixed("pen_up_mm", e.pen_up_m * 1e3, 3);
  j.field_fixed("home_travel_mm", run.home_travel_m() * 1e3, 3);
  j.field("pen_lifts", e.pen_lifts).field("bridged", p.bridged);
  j.field("pen_changes", run.plan.pen_changes()).key("pens").begin_array();
  for (const motion::Pen& pen : run.plan.pens)
    j.begin_object().field("name", pen.name).field("colour", pen.colour).end_object();
  j.end_array();
  j.newline().key("order").begin_object();
  j.field_fixed("travel_given_mm", p.order.travel_given * 1e3, 3);
  j.field_fixed("travel_greedy_mm", p.order.travel_greedy * 1e3, 3);
  j.field_fixed("travel_final_mm", p.order.travel_final * 1e3, 3);
  j.field("two_opt_evaluations", p.order.evaluations).field("two_opt_passes", p.order.passes);
  j.field("budget_spent", p.order.budget_spent).end_object();
}

// The time: sketchd's estimate and the preparation's own.
void json_times(JsonWriter& j, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  const TimeEstimate& e = res.main.time;
  const double load_ms = res.in.load_ms;
  j.newline().key("estimate_s").begin_object().field_fixed("total", e.total_s, 3);
  j.field_fixed("draw", e.draw_s, 3).field_fixed("travel", e.travel_s, 3);
  j.field_fixed("lift", e.lift_s, 3);
  j.field_fixed("mean_draw_speed_mm_s", e.mean_draw_speed_m_s * 1e3, 3);
  j.field("joint_limits", e.joint_limits).end_object();
  j.newline().key("prep_ms").begin_object().field_fixed("load", load_ms, 4);
  j.field_fixed("edges", p.ms.edges_ms, 4).field_fixed("trace", p.ms.trace_ms, 4);
  j.field_fixed("map", p.ms.map_ms, 4).field_fixed("cleanup", p.ms.cleanup_ms, 4);
  j.field_fixed("order", p.ms.order_ms, 4).field_fixed("faces", p.ms.faces_ms, 4);
  j.field_fixed("total", load_ms + p.ms.total_ms(), 4).end_object();
}

// The faces, the hatching and the budget's fit.
void json_tone_work(JsonWriter& j, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  const PrepareOptions& po = res.tg.po;
  report::json_faces(j, res);
  j.newline().key("hatching");
  if (toned(p.mode)) {
    j.begin_object().field_fixed("pen_width_mm", po.tone.pen_width_m * 1e3, 3);
    j.field_fixed("layer_cover", po.tone.layer_cover, 3);
    j.field_fixed("pitch_mm", p.tone.pitch_m * 1e3, 3).field("layers", po.tone.layers);
    j.field_fixed("face_highlights", p.faces.empty() ? 0.0 : po.tone.face_highlights, 2);
    j.field("layers_drawn", p.tone.layers_drawn).key("thresholds").begin_array();
    for (double v : p.tone.thresholds) j.fixed(v, 4);
    j.end_array().field("lines", p.tone.lines).field("links", p.tone.links);
    j.field_fixed("hatch_mm", p.hatch_length_m * 1e3, 2);
    j.field("salient_lines", p.salient_lines);
    j.field_fixed("salient_mm", p.salient_length_m * 1e3, 2).end_object();
  } else {
    j.null();
  }
  const BudgetFit& f = res.fit;
  const double total_s = res.main.time.total_s;
  j.newline().key("budget").begin_object().field_fixed("budget_s", f.budget_s, 1);
  j.field("fits", f.budget_s <= 0 || total_s <= f.budget_s);
  j.field_fixed("whole_s", f.full_s, 3).field("fitted", f.fitted);
  j.field_fixed("tone_scale", f.scale, 4);
  j.field_fixed("salient_min_mm", f.salient_min_mm, 3);
  j.field_fixed("lines_min_mm", f.lines_min_mm, 3).field("features", to_string(f.features));
  j.field("tries", f.tries)
      .field_fixed("ms", f.ms, 2)
      .field("dropped", f.dropped.empty() ? "nothing" : f.dropped);
  j.end_object();
}

// A run's tone self-check (null when there is none).
void json_tone_check(JsonWriter& j, const PlanRequest& r, const PlanRun& x) {
  if (!x.tone) {
    j.null();
    return;
  }
  auto score = [&](const ToneScore& t) {
    j.begin_object().field_fixed("ssim", t.ssim, 4).field_fixed("corr", t.corr, 4);
    j.field_fixed("picture_dark", t.picture_dark, 4);
    j.field_fixed("drawing_dark", t.drawing_dark, 4).end_object();
  };
  j.begin_object().field_fixed("ssim", x.tone->whole.ssim, 4);
  j.field_fixed("corr", x.tone->whole.corr, 4);
  j.field_fixed("picture_dark", x.tone->whole.picture_dark, 4);
  j.field_fixed("drawing_dark", x.tone->whole.drawing_dark, 4);
  j.field_fixed("view_blur_mm", r.view.blur_m * 1e3, 3);
  j.field_fixed("pen_width_mm", r.view.pen_width_m * 1e3, 3);
  j.field_fixed("ms", x.check_ms, 2).key("faces").begin_array();
  for (const auto& b : x.tone->boxes) score(b);
  j.end_array().end_object();
}

// The tone self-check and, with --compare, the other runs against this one.
void json_checks(JsonWriter& j, const PlanRequest& r, const PlanResult& res) {
  const TimeEstimate& e = res.main.time;
  j.newline().key("tone");
  json_tone_check(j, r, res.main);
  if (res.grid) {
    const TimeEstimate& c = res.grid->time;
    j.newline().key("grid_hatching").begin_object().field("levels", 4);
    j.field_fixed("pitch_mm", 1.0, 1).field("strokes", c.strokes);
    j.field_fixed("pen_down_mm", c.pen_down_m * 1e3, 3).field_fixed("estimate_s", c.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / c.total_s, 4).key("tone");
    json_tone_check(j, r, *res.grid);
    j.end_object();
  }
  if (res.paper) {
    const TimeEstimate& b = res.paper->time;
    j.newline().key("paper_method").begin_object().field("strokes", b.strokes);
    j.field_fixed("pen_down_mm", b.pen_down_m * 1e3, 3);
    j.field_fixed("pen_up_mm", b.pen_up_m * 1e3, 3).field_fixed("estimate_s", b.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / b.total_s, 4);
    j.field_fixed("pen_down_ratio", e.pen_down_m / b.pen_down_m, 4).end_object();
  }
  if (res.edges) {
    const TimeEstimate& c = res.edges->time;
    j.newline().key("edge_mode").begin_object().field("strokes", c.strokes);
    j.field_fixed("pen_down_mm", c.pen_down_m * 1e3, 3).field_fixed("estimate_s", c.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / c.total_s, 4);
    j.field_fixed("pen_down_ratio", e.pen_down_m / c.pen_down_m, 4).key("tone");
    json_tone_check(j, r, *res.edges);
    j.end_object();
  }
}

// ---- Text

// The head: the input, the region, the mode, and what the lines cover.
void text_input(std::string& t, const PlanRequest& r, const PlanResult& res) {
  const PlanRun& run = res.main;
  const Prepared& p = run.prep;
  const PrepareOptions& po = res.tg.po;
  const SvgDrawing* drawing = res.drawing ? &*res.drawing : nullptr;
  const LoadedImage& img = res.in.img;
  if (drawing)
    appendf(t, "sketch-plan: %s (SVG), order %s\n", r.image.c_str(), to_string(po.order));
  else
    appendf(t, "sketch-plan: %s (%dx%d px, used %dx%d), %s, order %s\n", r.image.c_str(),
            img.source_width, img.source_height, img.gray.cols, img.gray.rows, to_string(p.mode),
            to_string(po.order));
  appendf(t, "  region      %.1f x %.1f mm at (%.1f, %.1f) mm; home (%.1f, %.1f) mm\n",
          (po.region.x_max_m - po.region.x_min_m) * 1e3,
          (po.region.y_max_m - po.region.y_min_m) * 1e3, po.region.x_min_m * 1e3,
          po.region.y_min_m * 1e3, p.home_m.x * 1e3, p.home_m.y * 1e3);
  if (po.mode == TraceMode::automatic && !drawing)
    appendf(t, "  mode        %s, chosen: %s\n", to_string(p.mode), p.mode_reason.c_str());
  if (drawing) {
    appendf(t, "  svg         %d shapes on a %.4g x %.4g page, %s; curves flattened to %.3g mm\n",
            drawing->shapes, drawing->page.w, drawing->page.h,
            r.actual_size ? "at its actual size" : "fitted to the region", r.flatten_mm);
    for (const auto& n : drawing->notes) appendf(t, "  note        %s\n", n.c_str());
  } else if (p.mode == TraceMode::ink)
    appendf(t,
            "  ink         threshold %d (%s) after the paper's shading (%d px disc); %.1f %% of "
            "the picture, lines %.1f px wide; %d skeleton px, %.2f %% within 1 px of a "
            "stroke%s\n",
            p.ink->threshold, po.ink.threshold < 0 ? "Otsu" : "given", p.ink->background_px,
            100 * p.ink->ink_fraction, p.ink_width_px, p.edges.pixels, 100 * run.coverage,
            p.filled ? "; wide ink filled" : "");
  else
    appendf(t, "  edges       Canny %.0f/%.0f (%s), %d edge px, %.2f %% within 1 px of a stroke\n",
            p.edges.low, p.edges.high, auto_canny(r) ? "automatic" : "given", p.edges.pixels,
            100 * run.coverage);
}

// The strokes, the lengths, the order and the times.
void text_plan(std::string& t, const PlanResult& res) {
  const PlanRun& run = res.main;
  const Prepared& p = run.prep;
  const TimeEstimate& e = run.time;
  appendf(t,
          "  strokes     %d (%d closed, %d points; traced %d, gaps bridged %d, merged %d, dropped "
          "%d, joined %d)\n",
          e.strokes, run.closed, run.points, p.traced, p.bridged, p.merged, p.dropped,
          p.order.joins);
  appendf(t,
          "  pen down    %.1f mm (%.2fx the line length %.1f mm; %.1f mm of it retraced); pen up "
          "%.1f mm between strokes + %.1f mm from home\n",
          e.pen_down_m * 1e3, p.edge_length_m > 0 ? e.pen_down_m / p.edge_length_m : 0.0,
          p.edge_length_m * 1e3, run.retraced_m * 1e3, e.pen_up_m * 1e3, run.home_travel_m() * 1e3);
  appendf(t, "  travel      as traced %.1f mm, greedy %.1f mm, final %.1f mm (from home)\n",
          p.order.travel_given * 1e3, p.order.travel_greedy * 1e3, p.order.travel_final * 1e3);
  appendf(t, "  pen lifts   %d\n", e.pen_lifts);
  if (!run.plan.pens.empty()) {
    std::string names;
    for (std::size_t k = 0; k < run.plan.pens.size(); ++k)
      names += (k == 0 ? "" : ", ") + run.plan.pen_label(static_cast<int>(k));
    appendf(t, "  pens        %zu, drawn in order (%d changes, sketchd waits at each): %s\n",
            run.plan.pens.size(), run.plan.pen_changes(), names.c_str());
  }
  appendf(
      t,
      "  est. time   %.1f s: draw %.1f s (mean %.1f mm/s), travel %.1f s, lift/lower %.1f s "
      "[%s]\n",
      e.total_s, e.draw_s, e.mean_draw_speed_m_s * 1e3, e.travel_s, e.lift_s,
      res.tg.robot ? "config limits, joint speeds applied" : "default limits, table frame only");
  appendf(t,
          "  prep time   %.2f ms: load %.2f, edges %.2f, trace %.2f, map %.2f, clean-up %.2f, "
          "order %.2f\n",
          res.in.load_ms + p.ms.total_ms(), res.in.load_ms, p.ms.edges_ms, p.ms.trace_ms,
          p.ms.map_ms, p.ms.cleanup_ms, p.ms.order_ms);
}

// --compare's other runs, the faces, the hatching and the budget.
void text_tone_work(std::string& t, const PlanResult& res) {
  const Prepared& p = res.main.prep;
  const TimeEstimate& e = res.main.time;
  const PrepareOptions& po = res.tg.po;
  if (res.paper) {
    const TimeEstimate& b = res.paper->time;
    appendf(t,
            "  paper       border following, order as found: %d strokes, %.1f mm down, %.1f mm "
            "up, %.1f s; this plan takes %.2fx the time, %.2fx the pen-down length\n",
            b.strokes, b.pen_down_m * 1e3, b.pen_up_m * 1e3, b.total_s, e.total_s / b.total_s,
            e.pen_down_m / b.pen_down_m);
  }
  if (res.edges) {
    const TimeEstimate& c = res.edges->time;
    appendf(t,
            "  edge mode   each Canny edge once: %d strokes, %.1f mm down, %.1f s; this plan "
            "takes %.2fx the time, %.2fx the pen-down length\n",
            c.strokes, c.pen_down_m * 1e3, c.total_s, e.total_s / c.total_s,
            e.pen_down_m / c.pen_down_m);
  }
  report::text_faces(t, res);
  if (toned(p.mode)) {
    appendf(t,
            "  tone        %d of %d layers at %.2f mm pitch (pen %.2f mm), %d hatch lines linked "
            "%d times, %.0f mm; salient lines %d, %.0f mm\n",
            p.tone.layers_drawn, po.tone.layers, p.tone.pitch_m * 1e3, po.tone.pen_width_m * 1e3,
            p.tone.lines, p.tone.links, p.hatch_length_m * 1e3, p.salient_lines,
            p.salient_length_m * 1e3);
  }
  const BudgetFit& f = res.fit;
  if (f.budget_s <= 0) return;
  if (f.fitted)
    appendf(t,
            "  budget      %.0f s: the whole %s takes %.0f s; dropped %s to fit (%d tries, %.0f "
            "ms)\n",
            f.budget_s, toned(p.mode) ? "tone" : "drawing", f.full_s, f.dropped.c_str(), f.tries,
            f.ms);
  else
    appendf(t, "  budget      %.0f s: %s\n", f.budget_s,
            e.total_s <= f.budget_s ? "fits, nothing dropped" : "over it");
}

// A run's tone self-check, one line.
void text_tone_check(std::string& t, const PlanRequest& r, const char* what, const PlanRun& x) {
  if (!x.tone) return;
  appendf(t, "  %-11s blurred %.1f mm: SSIM %.3f, corr %.3f; dark %.2f (picture %.2f)", what,
          r.view.blur_m * 1e3, x.tone->whole.ssim, x.tone->whole.corr, x.tone->whole.drawing_dark,
          x.tone->whole.picture_dark);
  for (const auto& b : x.tone->boxes) appendf(t, "; face SSIM %.3f, corr %.3f", b.ssim, b.corr);
  appendf(t, "; %.0f s\n", x.time.total_s);
}

}  // namespace

std::string plan_report_json(const PlanRequest& r, const PlanResult& res) {
  JsonWriter j;
  j.begin_object();
  json_request(j, r, res);
  json_lines(j, res);
  json_times(j, res);
  json_tone_work(j, res);
  json_checks(j, r, res);
  j.end_object();
  return j.str() + "\n";
}

std::string plan_report_text(const PlanRequest& r, const PlanResult& res) {
  std::string t;
  text_input(t, r, res);
  text_plan(t, res);
  text_tone_work(t, res);
  text_tone_check(t, r, "tone check", res.main);
  if (res.edges) text_tone_check(t, r, "edge mode", *res.edges);
  if (res.grid) text_tone_check(t, r, "grid hatch", *res.grid);
  return t;
}

}  // namespace sketchbot::vision
