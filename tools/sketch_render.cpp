// sketch-render: a drawing run's plan and log → the overlay of planned and executed strokes (SVG
// and PNG) and the report (text and JSON). docs/drawing.md.
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/run_stats.hpp"
#include "sketchbot/vision/run_report.hpp"

namespace {

using namespace sketchbot;

constexpr const char* kHead =
    R"(usage: sketch-render --plan PLAN.yaml --log LOG.csv [--log LOG2.csv ...] -o DIR [options]

Reads a drawing run back: the plan sketchd drew and the log it wrote (several logs, in order:
a stopped drawing and its sketchd --resume runs, rendered as one). Writes into DIR:
  overlay.svg, overlay.png   planned strokes (wide, light blue) under the executed pen path
  report.txt, report.json    end-effector error per axis in the table frame (mean, mean squared
                             error, variance, max: the paper's Table 3 figures), deviation from
                             the planned strokes, time per phase, pen lifts, pen-down and pen-up
                             length, the loop timing, and where it all came from

)";

struct Options {
  std::string plan, log, out_dir, stats, config, title;
  std::vector<std::string> logs;  ///< every --log, in order (a drawing and its resumptions)
  static std::string log_joined(const std::vector<std::string>& logs) {
    std::string s;
    for (const std::string& l : logs) s += (s.empty() ? "" : " + ") + l;
    return s;
  }
};

// The command line, declared once (the parser and --help).
tools::Flags render_flags(Options& o, bool& help) {
  tools::Flags f(kHead);
  f.add("--plan", "PLAN.yaml", "the plan sketchd drew", tools::text(o.plan))
      .add("--log", "LOG.csv",
           "the log it wrote (repeatable: a stopped drawing and its --resume runs, in order)",
           [&o](std::string_view v) -> Result<> {
             if (v.empty()) return fail("a file name");
             o.logs.emplace_back(v);
             o.log = o.logs.size() == 1 ? o.logs.front() : Options::log_joined(o.logs);
             return ok();
           })
      .add("-o", "DIR", "where the overlay and the report go", tools::text(o.out_dir))
      .add("--stats", "S.json",
           "sketchd's --stats output: the stop reason and the loop timing (of the last run)",
           tools::text(o.stats))
      .add("--config", "C", "the robot config: the planned path time under its limits",
           tools::text(o.config))
      .add("--title", "TEXT", "the pictures' title", tools::text(o.title, "a title"))
      .on("-h, --help", "this text", help);
  return f;
}

Result<Options> parse(const std::vector<std::string_view>& args, bool& help) {
  Options o;
  const tools::Flags flags = render_flags(o, help);
  const Result<> r = flags.parse(args, help, [](std::string_view a) -> Result<> {
    return fail("unknown argument " + std::string(a) + " (see --help)");
  });
  if (!r) return Error{r.error()};
  if (help) return o;
  if (o.plan.empty() || o.log.empty() || o.out_dir.empty()) {
    return fail("--plan, --log and -o are required (see --help)");
  }
  return o;
}

double plan_length(const motion::Plan& p, double* up) {
  double down = 0;
  *up = 0;
  for (std::size_t k = 0; k < p.strokes.size(); ++k) {
    const auto& q = p.strokes[k].points_m;
    for (std::size_t i = 1; i < q.size(); ++i)
      down += std::hypot(q[i][0] - q[i - 1][0], q[i][1] - q[i - 1][1]);
    if (k > 0) {
      const auto& a = p.strokes[k - 1].points_m.back();
      *up += std::hypot(q.front()[0] - a[0], q.front()[1] - a[1]);
    }
  }
  return down;
}

// What a drawing run came to: the plan against the log (and sketchd's stats, if given), for
// people (to_text, report.txt) and programs (to_json, report.json).
struct DrawingReport {
  const Options& o;
  const motion::Plan& plan;
  const vision::RunReport& r;
  const std::optional<rt::RunStats>& st;  ///< sketchd's --stats, read
  std::string stats;                      ///< its text as sketchd wrote it, or ""
  std::string config_name;
  std::optional<double> planned_s;
  int strokes = 0;
  double plan_down = 0, plan_up = 0;
  std::string reason{};
  bool complete = false;
  std::uint64_t gaps = 0, missing = 0;
  bool log_complete = false;
  std::string log_state{};

  [[nodiscard]] std::string to_text() const;
  [[nodiscard]] std::string to_json() const;
};

DrawingReport drawing_report(const Options& o, const motion::Plan& plan, const vision::RunReport& r,
                             const std::optional<rt::RunStats>& st, const std::string& stats,
                             const std::string& config_name, std::optional<double> planned_s) {
  DrawingReport d{o, plan, r, st, stats, config_name, planned_s};
  d.plan_down = plan_length(plan, &d.plan_up);
  d.strokes = static_cast<int>(plan.strokes.size());
  d.reason = st ? st->reason : std::string();
  // Complete: sketchd says so (its stop reason, when its stats are given); without them, every
  // stroke has pen-down samples and the log left the draw phase.
  d.complete = !d.reason.empty() ? d.reason == "done"
                                 : r.strokes_started == d.strokes && r.final_phase != "approach" &&
                                       r.final_phase != "draw";
  // The log: every cycle there? Gaps in its cycle numbers, and rows short of the cycles
  // sketchd's stats count (records dropped at the end show only there).
  d.missing = r.log_missing_cycles;
  d.gaps = r.log_gaps;
  if (r.has_cycles && st && st->timing.cycles > r.rows + d.missing) {
    d.missing = st->timing.cycles - r.rows;
    ++d.gaps;
  }
  d.log_complete = r.has_cycles && d.missing == 0;
  d.log_state = !r.has_cycles    ? "no cycle column: gaps cannot be seen"
                : d.log_complete ? "every cycle"
                                 : "GAPS: " + std::to_string(d.gaps) + " gap(s), " +
                                       std::to_string(d.missing) + " cycle(s) missing";
  if (st && st->log_dropped > 0)
    d.log_state +=
        "; sketchd dropped " + std::to_string(st->log_dropped) + " record(s) (ring full)";
  return d;
}

std::string DrawingReport::to_text() const {
  const auto& e = r.error;
  std::string t;
  tools::appendf(t, "sketchbot drawing report\n");
  tools::appendf(t, "  plan        %s (%d strokes, %d pen lifts%s%s)\n", o.plan.c_str(), strokes,
                 strokes - 1, plan.source.image.empty() ? "" : ", from ",
                 plan.source.image.c_str());
  tools::appendf(t, "  config      %s\n",
                 config_name.empty() ? "(not given)" : config_name.c_str());
  tools::appendf(t, "  log         %s (%zu rows, cycle %.1f ms; %s)\n", o.log.c_str(), r.rows,
                 r.period_s * 1e3, log_state.c_str());
  tools::appendf(t, "  result      %s: %s, final phase %s, %d of %d strokes drawn\n",
                 complete ? "complete" : "INCOMPLETE",
                 reason.empty() ? "(no stats)" : reason.c_str(), r.final_phase.c_str(),
                 r.strokes_started, strokes);
  tools::appendf(
      t,
      "  time        %.2f s of controller time: approach %.2f s, draw %.2f s, return %.2f s, "
      "paused %.2f s, pen changes %.2f s, stop %.2f s",
      r.controller_time_s, r.approach_s, r.draw_s, r.return_s, r.paused_s, r.change_s, r.stop_s);
  if (planned_s) tools::appendf(t, " (planned path %.2f s)", *planned_s);
  t += "\n";
  tools::appendf(
      t,
      "  length      pen down %.1f mm planned, %.1f mm executed; pen up %.1f mm planned, "
      "%.1f mm executed\n",
      plan_down * 1e3, r.executed_down_m * 1e3, plan_up * 1e3, r.executed_up_m * 1e3);
  tools::appendf(
      t, "  error       end effector, table frame, measured - reference, %llu pen-down samples\n",
      static_cast<unsigned long long>(e.samples));
  tools::appendf(t, "                         x          y          z\n");
  tools::appendf(t, "    mean        %9.4f  %9.4f  %9.4f  mm\n", e.mean[0] * 1e3, e.mean[1] * 1e3,
                 e.mean[2] * 1e3);
  tools::appendf(t, "    MSE         %9.4f  %9.4f  %9.4f  mm^2\n", e.mse[0] * 1e6, e.mse[1] * 1e6,
                 e.mse[2] * 1e6);
  tools::appendf(t, "    variance    %9.4f  %9.4f  %9.4f  mm^2\n", e.variance[0] * 1e6,
                 e.variance[1] * 1e6, e.variance[2] * 1e6);
  tools::appendf(t, "    max |e|     %9.4f  %9.4f  %9.4f  mm\n", e.max_abs[0] * 1e3,
                 e.max_abs[1] * 1e3, e.max_abs[2] * 1e3);
  tools::appendf(t, "    in the plane: RMS %.3f mm, max %.3f mm\n", e.rms_xy * 1e3, e.max_xy * 1e3);
  tools::appendf(t, "  deviation   from the planned strokes: RMS %.3f mm, max %.3f mm\n",
                 r.deviation_rms_m * 1e3, r.deviation_max_m * 1e3);
  const vision::MotionFigures& m = r.motion;
  auto mm = [](double v) {
    char b[32];
    if (std::isfinite(v)) {
      std::snprintf(b, sizeof b, "%.2f mm", v * 1e3);
    } else {
      std::snprintf(b, sizeof b, "none");
    }
    return std::string(b);
  };
  tools::appendf(t,
                 "  motion      pen down %.2f s (mean %.2f mm/s), %d hops %.2f s (%.3f s each); "
                 "reference off the plan at most %.4f mm; lowest hop %s (hops >= 6 mm: %s) "
                 "away from take-off and landing\n",
                 m.pen_down_s, m.pen_down_s > 0 ? plan_down * 1e3 / m.pen_down_s : 0.0, m.hops,
                 m.hops_s, m.hops > 0 ? m.hops_s / m.hops : 0.0, m.reference_off_plan_max_m * 1e3,
                 mm(m.lowest_up_m).c_str(), mm(m.lowest_up_full_m).c_str());
  if (st) {
    const rt::TimingFigures& tf = st->timing;
    tools::appendf(
        t,
        "  loop        %s clock, %llu cycles, %llu overruns; compute p50 %.0f us, p99 %.0f us, "
        "max %.1f us",
        tf.clock.c_str(), static_cast<unsigned long long>(tf.cycles),
        static_cast<unsigned long long>(tf.overruns), tf.compute.p50_us, tf.compute.p99_us,
        tf.compute.max_us);
    if (tf.clock == "real")
      tools::appendf(t, "; wake-up latency p50 %.0f us, p99 %.0f us", tf.wake_latency.p50_us,
                     tf.wake_latency.p99_us);
    t += "\n";
  }
  t += "  pictures    overlay.svg, overlay.png\n";

  return t;
}

std::string DrawingReport::to_json() const {
  const auto& e = r.error;
  JsonWriter j;
  j.begin_object().field("plan", o.plan).field("plan_image", plan.source.image).key("config");
  if (config_name.empty()) {
    j.null();
  } else {
    j.value(config_name);
  }
  j.field("log", o.log);
  j.newline().field("complete", complete).key("reason");
  if (reason.empty()) {
    j.null();
  } else {
    j.value(reason);
  }
  j.field("final_phase", r.final_phase).field("strokes", strokes);
  j.field("strokes_drawn", r.strokes_started).field("pen_lifts", strokes - 1);
  j.newline().field("log_complete", log_complete).field("log_gaps", gaps);
  j.field("log_missing_cycles", missing);
  j.newline().key("time_s").begin_object().field_fixed("controller", r.controller_time_s, 4);
  j.field_fixed("approach", r.approach_s, 4).field_fixed("draw", r.draw_s, 4);
  j.field_fixed("return", r.return_s, 4).field_fixed("paused", r.paused_s, 4);
  j.field_fixed("pen_changes", r.change_s, 4).field_fixed("stop", r.stop_s, 4).key("planned_path");
  if (planned_s) {
    j.fixed(*planned_s, 6);
  } else {
    j.null();
  }
  j.end_object();
  j.newline().key("length_mm").begin_object().field_fixed("planned_down", plan_down * 1e3, 3);
  j.field_fixed("executed_down", r.executed_down_m * 1e3, 3);
  j.field_fixed("planned_up", plan_up * 1e3, 3);
  j.field_fixed("executed_up", r.executed_up_m * 1e3, 3).end_object();
  auto xyz = [&](std::string_view key, const auto& v, double scale, int decimals) {
    j.key(key).begin_array();
    for (int k = 0; k < 3; ++k) j.fixed(v[static_cast<std::size_t>(k)] * scale, decimals);
    j.end_array();
  };
  j.newline().key("error_mm").begin_object().field("samples", e.samples);
  xyz("mean", e.mean, 1e3, 5);
  xyz("max_abs", e.max_abs, 1e3, 5);
  j.field_fixed("rms_xy", e.rms_xy * 1e3, 5).field_fixed("max_xy", e.max_xy * 1e3, 5);
  j.end_object();
  j.newline().key("error_mm2").begin_object();
  xyz("mse", e.mse, 1e6, 6);
  xyz("variance", e.variance, 1e6, 6);
  j.end_object();
  j.newline().key("deviation_mm").begin_object().field_fixed("rms", r.deviation_rms_m * 1e3, 5);
  j.field_fixed("max", r.deviation_max_m * 1e3, 5).end_object();
  const vision::MotionFigures& m = r.motion;
  auto mm_or_null = [&](std::string_view key, double v) {
    j.key(key);
    if (std::isfinite(v)) {
      j.fixed(v * 1e3, 4);
    } else {
      j.null();
    }
  };
  j.newline().key("motion").begin_object().field_fixed("pen_down_s", m.pen_down_s, 3);
  j.field_fixed("mean_down_speed_mm_s", m.pen_down_s > 0 ? plan_down * 1e3 / m.pen_down_s : 0.0, 3);
  j.field("hops", m.hops).field_fixed("hops_s", m.hops_s, 3);
  j.field_fixed("hop_s", m.hops > 0 ? m.hops_s / m.hops : 0.0, 4);
  j.field_fixed("reference_off_plan_max_mm", m.reference_off_plan_max_m * 1e3, 5);
  mm_or_null("lowest_hop_mm", m.lowest_up_m);
  mm_or_null("lowest_full_hop_mm", m.lowest_up_full_m);
  j.end_object();
  j.newline().key("loop");
  if (stats.empty()) {
    j.null();
  } else {
    j.json(stats);  // sketchd's own JSON, as it wrote it
  }
  j.end_object();
  return j.str() + "\n";
}

int run(const Options& o) {
  config::Diagnostics pdiag(o.plan);
  auto plan = motion::load_plan(o.plan, pdiag);
  if (!plan) {
    std::fputs(pdiag.format_all().c_str(), stderr);
    return 1;
  }
  std::vector<vision::RunReport> runs;
  for (const std::string& log : o.logs) {
    config::Diagnostics ldiag(log);
    auto one = vision::read_run_log(log, *plan, ldiag);
    if (!one) {
      std::fputs(ldiag.format_all().c_str(), stderr);
      return 1;
    }
    runs.push_back(std::move(*one));
  }
  const std::optional<vision::RunReport> run = vision::merge_run_reports(runs);
  std::string stats;
  std::optional<rt::RunStats> st;
  if (!o.stats.empty()) {
    stats = tools::read_file(o.stats);
    Result<rt::RunStats> read = rt::RunStats::parse(stats, o.stats);
    if (!read) {
      std::fprintf(stderr, "sketch-render: not sketchd's --stats output: %s\n",
                   read.error().c_str());
      return 1;
    }
    st = std::move(*read);
    while (!stats.empty() && (stats.back() == '\n' || stats.back() == ' ')) stats.pop_back();
  }
  std::optional<double> planned_s;
  std::string config_name = o.config.empty() ? (st ? st->config : std::string()) : o.config;
  if (!o.config.empty()) {
    auto setup = tools::load_setup_or_report(o.config);
    if (!setup) return 1;
    config::RobotConfig* cfg = &setup->robot;
    auto g = motion::path_geometry(*cfg);
    Result<motion::TimedPath> path = g ? motion::TimedPath::build(*plan, cfg->motion, *g)
                                       : Result<motion::TimedPath>(Error{g.error()});
    if (!path) {
      std::fprintf(stderr, "sketch-render: %s: %s\n", o.config.c_str(), path.error().c_str());
      return 1;
    }
    planned_s = path->duration_s();
  }
  std::error_code ec;
  if (!std::filesystem::is_directory(o.out_dir, ec)) {
    std::fprintf(stderr, "sketch-render: %s: not a folder\n", o.out_dir.c_str());
    return 1;
  }

  const DrawingReport rep = drawing_report(o, *plan, *run, st, stats, config_name, planned_s);
  const std::string title =
      o.title.empty() ? "sketchbot: " + std::filesystem::path(o.plan).filename().string() : o.title;
  const std::string png = vision::overlay_png(*plan, *run);
  if (png.empty()) {
    std::fprintf(stderr, "sketch-render: the PNG could not be encoded\n");
    return 1;
  }
  const std::string t = rep.to_text();
  const std::filesystem::path d(o.out_dir);
  const std::vector<std::pair<std::string, std::string>> files = {
      {(d / "overlay.svg").string(), vision::overlay_svg(*plan, *run, title)},
      {(d / "overlay.png").string(), png},
      {(d / "report.txt").string(), t},
      {(d / "report.json").string(), rep.to_json()}};
  if (const Result<> w = tools::write_files_atomically(files); !w) {
    std::fprintf(stderr, "sketch-render: %s\n", w.error().c_str());
    return 1;
  }
  std::fputs(t.c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string_view> args(argv + 1, argv + argc);
  bool help = false;
  auto o = parse(args, help);
  if (help) {
    Options unused;
    bool h = false;
    std::fputs(render_flags(unused, h).help().c_str(), stdout);
    return 0;
  }
  if (!o) {
    std::fprintf(stderr, "sketch-render: %s\n", o.error().c_str());
    return 2;
  }
  return run(*o);
}
