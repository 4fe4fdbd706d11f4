#include "sketchbot/rt/run_stats.hpp"

#include <cmath>
#include <limits>

#include "sketchbot/config/yaml_document.hpp"
#include "sketchbot/config/yaml_reader.hpp"

namespace sketchbot::rt {

HistogramFigures HistogramFigures::of(const Histogram& h) {
  HistogramFigures f;
  f.count = h.count();
  f.min_us = static_cast<double>(h.min_ns()) / 1000.0;
  f.avg_us = h.avg_ns() / 1000.0;
  f.p50_us = h.percentile_us(0.5);
  f.p99_us = h.percentile_us(0.99);
  f.p999_us = h.percentile_us(0.999);
  f.max_us = static_cast<double>(h.max_ns()) / 1000.0;
  f.overflow = h.overflow();
  return f;
}

TimingFigures TimingFigures::of(const LoopTiming& t) {
  TimingFigures f;
  f.cycles = t.cycles;
  f.period_ms = static_cast<double>(t.period_ns) / 1e6;
  f.clock = t.clock_name();
  f.overruns = t.overruns;
  f.missed_slots = t.missed_slots;
  f.wake_latency = HistogramFigures::of(t.wake_latency);
  if (t.pacing == hal::Pacing::hardware) f.tick_interval = HistogramFigures::of(t.tick_interval);
  f.compute = HistogramFigures::of(t.compute);
  return f;
}

namespace {

void write_histogram(JsonWriter& w, std::string_view name, const HistogramFigures& h) {
  w.key(name).begin_object();
  w.field("count", h.count);
  w.field_fixed("min_us", h.min_us, 3).field_fixed("avg_us", h.avg_us, 3);
  w.field_fixed("p50_us", h.p50_us, 0).field_fixed("p99_us", h.p99_us, 0);
  w.field_fixed("p999_us", h.p999_us, 0).field_fixed("max_us", h.max_us, 3);
  w.field("overflow", h.overflow);
  w.end_object();
}

}  // namespace

void TimingFigures::write_json(JsonWriter& w) const {
  w.field("cycles", cycles).field_fixed("period_ms", period_ms, 3).field("clock", clock);
  w.field("overruns", overruns).field("missed_slots", missed_slots);
  w.newline();
  write_histogram(w, "wake_latency", wake_latency);
  if (tick_interval) write_histogram(w.newline(), "tick_interval", *tick_interval);
  write_histogram(w.newline(), "compute", compute);
}

std::optional<double> BackendFigures::counter(std::string_view key) const {
  for (const auto& [k, v] : counters) {
    if (k == key) return v;
  }
  return std::nullopt;
}

std::string RunStats::to_json() const {
  JsonWriter j;
  j.begin_object();
  timing.write_json(j);
  j.newline().field("reason", reason).field("exit_code", exit_code);
  j.field_fixed("startup_gap_ms", startup_gap_ms, 3);
  j.field_fixed("tracking_rms_mm", tracking_rms_mm, 4);
  j.field_fixed("tracking_max_mm", tracking_max_mm, 4);
  if (temperature) {
    j.newline().key("temperature").begin_object();
    j.field("hottest_joint", temperature->hottest_joint);
    j.field_fixed("max_c", temperature->max_c, 1).field("max_status", temperature->max_status);
    if (temperature->first_hot_s) j.field_fixed("first_hot_s", *temperature->first_hot_s, 2);
    j.end_object();
  }
  if (touch_off) {
    j.newline().key("touch_off").begin_object();
    j.field_fixed("configured_height_m", touch_off->configured_height_m, 6);
    j.key("points").begin_array();
    for (const TouchOffPoint& p : touch_off->points) {
      j.begin_object().field_fixed("x_m", p.x_m, 5).field_fixed("y_m", p.y_m, 5);
      j.field("contact", p.contact).field_fixed("z_m", p.z_m, 6);
      j.field_fixed("free_air_lag_m", p.free_air_lag_m, 6).end_object();
    }
    j.end_array();
    if (touch_off->height_m) j.field_fixed("height_m", *touch_off->height_m, 6);
    j.end_object();
  }
  if (progress) {
    const ProgressFigures& p = *progress;
    j.newline().key("progress").begin_object();
    j.field("plan_hash", p.plan_hash).field("config_hash", p.config_hash);
    j.field("strokes", p.strokes).field("completed_strokes", p.completed_strokes);
    j.field("last_completed_stroke", p.completed_strokes - 1).field("finished", p.finished);
    if (p.in_stroke) {
      j.key("in_stroke").begin_object().field("stroke", p.in_stroke->stroke);
      j.field("point", p.in_stroke->point);
      j.field_fixed("x_m", p.in_stroke->x_m, 7).field_fixed("y_m", p.in_stroke->y_m, 7);
      j.end_object();
    }
    j.field_fixed("paused_s", p.paused_s, 2).field("pauses", p.pauses);
    j.field("changes", p.changes).field_fixed("changed_s", p.changed_s, 2);
    j.field("stopped_at_change", p.stopped_at_change);
    j.field("dry_run", p.dry_run).field("resumed_from_stroke", p.resumed_from_stroke);
    j.end_object();
  }
  j.newline().field("log_dropped", log_dropped).field("log_rows", log_rows);
  j.field("log_writer", log_writer);
  j.newline().field("deactivated", deactivated);
  j.key("backend").begin_object().field("name", backend.name).field("pacing", backend.pacing);
  if (!backend.fault.empty()) j.field("fault", backend.fault);
  for (const auto& [key, value] : backend.counters) j.field(key, value);
  j.end_object();
  j.newline().field("config", config).field("plan", plan);
  j.end_object();
  return j.str() + "\n";
}

namespace {

using config::MapReader;
using config::Need;
constexpr double kBig = 1e300;
constexpr std::int64_t kCount = std::numeric_limits<std::int64_t>::max();

// A number the writer may have written as null (NaN, infinities).
void number_or_null(MapReader& m, config::Reader& r, std::string_view key, double& out) {
  const config::Node* v = m.required(key);
  if (v == nullptr) return;
  if (v->is_null()) {
    out = std::nan("");
  } else if (auto x = r.number(*v, m.path(key))) {
    out = *x;
  }
}

template <class I>
void count(MapReader& m, std::string_view key, I& out) {
  m.integer(key, out, 0, kCount, Need::required);
}

void read_histogram(MapReader& parent, std::string_view key, HistogramFigures& h) {
  auto m = parent.required_map(key);
  if (!m) return;
  count(*m, "count", h.count);
  for (const auto& [k, out] : {std::pair<std::string_view, double*>{"min_us", &h.min_us},
                               {"avg_us", &h.avg_us},
                               {"p50_us", &h.p50_us},
                               {"p99_us", &h.p99_us},
                               {"p999_us", &h.p999_us},
                               {"max_us", &h.max_us}}) {
    m->number(k, *out, -kBig, kBig, Need::required);
  }
  count(*m, "overflow", h.overflow);
  m->finish();
}

void read_timing(MapReader& root, TimingFigures& t) {
  count(root, "cycles", t.cycles);
  root.number("period_ms", t.period_ms, 0, kBig, Need::required);
  root.string("clock", t.clock, Need::required);
  count(root, "overruns", t.overruns);
  count(root, "missed_slots", t.missed_slots);
  read_histogram(root, "wake_latency", t.wake_latency);
  if (root.has("tick_interval")) read_histogram(root, "tick_interval", t.tick_interval.emplace());
  read_histogram(root, "compute", t.compute);
}

void read_temperature(MapReader& root, std::optional<TemperatureFigures>& out) {
  auto m = root.optional_map("temperature");
  if (!m) return;
  TemperatureFigures& t = out.emplace();
  m->string("hottest_joint", t.hottest_joint, Need::required);
  m->number("max_c", t.max_c, -kBig, kBig, Need::required);
  m->integer("max_status", t.max_status, 0, 3, Need::required);
  double first = 0;
  if (m->number("first_hot_s", first, 0, kBig)) t.first_hot_s = first;
  m->finish();
}

void read_touch_off(MapReader& root, config::Reader& r, std::optional<TouchOffFigures>& out) {
  auto m = root.optional_map("touch_off");
  if (!m) return;
  TouchOffFigures& t = out.emplace();
  m->number("configured_height_m", t.configured_height_m, -kBig, kBig, Need::required);
  if (const config::Node* list = m->required("points"); list && r.list(*list, m->path("points"))) {
    for (std::size_t i = 0; i < list->items.size(); ++i) {
      const config::Node& item = *list->items[i];
      const std::string path = config::Reader::item_path(m->path("points"), i);
      if (item.kind != config::NodeKind::mapping) {
        r.error(item, path, "expected a mapping");
        continue;
      }
      MapReader pm(r, item, path, item.mark);
      TouchOffPoint& p = t.points.emplace_back();
      pm.number("x_m", p.x_m, -kBig, kBig, Need::required);
      pm.number("y_m", p.y_m, -kBig, kBig, Need::required);
      pm.boolean("contact", p.contact, Need::required);
      pm.number("z_m", p.z_m, -kBig, kBig, Need::required);
      pm.number("free_air_lag_m", p.free_air_lag_m, -kBig, kBig, Need::required);
      pm.finish();
    }
  }
  double h = 0;
  if (m->number("height_m", h, -kBig, kBig)) t.height_m = h;
  m->finish();
}

void read_progress(MapReader& root, std::optional<ProgressFigures>& out) {
  auto m = root.optional_map("progress");
  if (!m) return;
  ProgressFigures& p = out.emplace();
  constexpr int kMany = 1 << 30;
  m->string("plan_hash", p.plan_hash, Need::required);
  m->string("config_hash", p.config_hash, Need::required);
  m->integer("strokes", p.strokes, 0, kMany, Need::required);
  m->integer("completed_strokes", p.completed_strokes, 0, kMany, Need::required);
  int last = 0;  // completed_strokes − 1, for people
  m->integer("last_completed_stroke", last, -1, kMany, Need::required);
  m->boolean("finished", p.finished, Need::required);
  if (auto in = m->optional_map("in_stroke")) {
    ProgressFigures::InStroke& s = p.in_stroke.emplace();
    in->integer("stroke", s.stroke, 0, kMany, Need::required);
    in->integer("point", s.point, 0, kMany, Need::required);
    in->number("x_m", s.x_m, -1e3, 1e3, Need::required);
    in->number("y_m", s.y_m, -1e3, 1e3, Need::required);
    in->finish();
  }
  m->number("paused_s", p.paused_s, 0, kBig, Need::required);
  m->integer("pauses", p.pauses, 0, kMany, Need::required);
  m->integer("changes", p.changes, 0, kMany);
  m->number("changed_s", p.changed_s, 0, kBig);
  m->boolean("stopped_at_change", p.stopped_at_change);
  m->boolean("dry_run", p.dry_run, Need::required);
  m->integer("resumed_from_stroke", p.resumed_from_stroke, 0, kMany, Need::required);
  m->finish();
}

void read_backend(MapReader& root, config::Reader& r, BackendFigures& b) {
  const config::Node* node = root.required("backend");
  if (node == nullptr) return;
  if (node->kind != config::NodeKind::mapping) {
    r.error(*node, root.path("backend"), "expected a mapping");
    return;
  }
  // name, pacing and fault; the rest are the backend's own counters, each a number (null: it
  // was not finite).
  MapReader m(r, *node, root.path("backend"), node->mark);
  m.string("name", b.name, Need::required);
  m.string("pacing", b.pacing, Need::required);
  m.string("fault", b.fault);
  for (const auto& [k, v] : node->entries) {
    const std::string& key = k->text;
    if (key == "name" || key == "pacing" || key == "fault") continue;
    double x = std::nan("");
    if (!v->is_null()) {
      auto n = r.number(*v, m.path(key));
      if (!n) continue;
      x = *n;
    }
    b.counters.emplace_back(key, x);
  }
}

}  // namespace

namespace {

Result<RunStats> read(const std::optional<config::Document>& doc, config::Diagnostics& diag) {
  if (!doc) return fail(diag.format_all());
  config::Reader r(diag);
  MapReader root(r, doc->root());
  RunStats s;
  if (root.valid()) {
    read_timing(root, s.timing);
    root.string("reason", s.reason, Need::required);
    root.integer("exit_code", s.exit_code, 0, 255, Need::required);
    root.number("startup_gap_ms", s.startup_gap_ms, 0, kBig, Need::required);
    number_or_null(root, r, "tracking_rms_mm", s.tracking_rms_mm);
    number_or_null(root, r, "tracking_max_mm", s.tracking_max_mm);
    read_temperature(root, s.temperature);
    read_touch_off(root, r, s.touch_off);
    read_progress(root, s.progress);
    count(root, "log_dropped", s.log_dropped);
    count(root, "log_rows", s.log_rows);
    root.string("log_writer", s.log_writer, Need::required);
    root.boolean("deactivated", s.deactivated, Need::required);
    read_backend(root, r, s.backend);
    root.string("config", s.config, Need::required);
    root.string("plan", s.plan, Need::required);
    root.finish();
  }
  if (!diag.ok()) return fail(diag.format_all());
  return s;
}

}  // namespace

Result<RunStats> RunStats::parse(std::string_view text, const std::string& name) {
  config::Diagnostics diag(name);
  return read(config::Document::parse(text, diag), diag);
}

Result<RunStats> RunStats::load(const std::string& path) {
  config::Diagnostics diag(path);
  return read(config::Document::load(path, diag), diag);
}

}  // namespace sketchbot::rt
