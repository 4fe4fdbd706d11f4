#include "sketchd/run_report.hpp"

#include <cstdio>

#include "common/cli_support.hpp"
#include "common/yaml_edit.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/rt/run_stats.hpp"

namespace sketchbot::tools {

TouchOffSummary summarize_touch_off(const rt::Controller& controller, const rt::ProbeOptions& probe,
                                    const config::RobotConfig& cfg) {
  TouchOffSummary touch;
  touch.all_found = controller.probes_done() == probe.count;
  double sum = 0;
  touch.min_m = 1e300;
  touch.max_m = -1e300;
  for (std::size_t i = 0; i < controller.probes_done(); ++i) {
    const rt::ProbeResult& pr = controller.probe_result(i);
    touch.all_found = touch.all_found && pr.found;
    if (pr.found) {
      std::printf(
          "touch-off: point %zu (x %.4f, y %.4f m): the paper at z %+.2f mm (configured %+.2f "
          "mm, %+.2f mm off; free-air lag %+.2f mm)\n",
          i + 1, pr.x_m, pr.y_m, pr.z_m * 1e3, cfg.table.drawing_height_m * 1e3,
          (pr.z_m - cfg.table.drawing_height_m) * 1e3, pr.baseline_m * 1e3);
      sum += pr.z_m;
      touch.min_m = std::min(touch.min_m, pr.z_m);
      touch.max_m = std::max(touch.max_m, pr.z_m);
    } else {
      std::printf(
          "touch-off: point %zu (x %.4f, y %.4f m): no contact down to %.1f mm below the "
          "configured paper (z %+.2f mm): is the paper there, and the table where the "
          "calibration says?\n",
          i + 1, pr.x_m, pr.y_m, probe.below_m * 1e3, pr.z_m * 1e3);
    }
  }
  if (touch.all_found && controller.probes_done() > 0) {
    touch.mean_m = sum / static_cast<double>(controller.probes_done());
    std::printf("touch-off: table.drawing_height_m: %.5f (mean of %zu, spread %.2f mm)\n",
                touch.mean_m, controller.probes_done(), (touch.max_m - touch.min_m) * 1e3);
    if (touch.max_m - touch.min_m > 1e-3) {
      std::printf(
          "touch-off: warning: the points differ by more than 1 mm: the table is tilted "
          "against the calibration; calibrate again (sketch-calibrate)\n");
    }
  }
  return touch;
}

void print_fault(const hal::BackendReport& r) {
  if (!r.fault.empty()) std::printf("sketchd: backend: %s\n", r.fault.c_str());
}

int RunEnd::exit_code() const {
  const int code = rt::exit_code(reason);
  return !run.deactivated ? kExitNotDeactivated : code != 0 ? code : log_ok ? 0 : 1;
}

void print_run_end(const RunEnd& e) {
  const rt::LoopResult& result = e.run.loop;
  std::printf("sketchd: %s after %llu cycles (%.2f s of controller time)\n",
              e.reason == rt::StopReason::cycle_limit ? rt::to_string(e.reason)
                                                      : e.controller.describe().c_str(),
              static_cast<unsigned long long>(result.cycles), result.controller_time_s);
  if (e.reason == rt::StopReason::backend_fault) print_fault(e.run.backend);
  std::fputs(e.timing.summary().c_str(), stdout);
  std::printf(
      "start-up: %.2f ms from activate() to the loop (the first read and the plan's "
      "start)\n",
      static_cast<double>(e.run.startup_gap_ns) * 1e-6);
  const rt::TrackingStats& tr = e.writer.tracking();
  std::printf("tracking (pen down, table frame): RMS %.3f mm, max %.3f mm over %llu samples\n",
              tr.rms_m() * 1e3, tr.max_m * 1e3,
              static_cast<unsigned long long>(tr.pen_down_samples));
  for (const std::string& line : e.run.backend.lines) std::printf("%s\n", line.c_str());
  const rt::ThermalStats& th = e.writer.thermal();
  if (th.joint >= 0) {
    std::printf("temperature: hottest %s at %.1f °C, status %d at most\n",
                e.cfg.joints[static_cast<std::size_t>(th.joint)].name.c_str(), th.max_c,
                th.max_status);
  }
  if (result.log_dropped > 0) {
    std::fprintf(stderr,
                 "sketchd: warning: %llu log records dropped (ring full): the log has gaps "
                 "(its cycle column shows where)\n",
                 static_cast<unsigned long long>(result.log_dropped));
  }
  if (!e.run.deactivated) std::fprintf(stderr, "sketchd: %s\n", e.run.deactivated.error().c_str());
  if (!e.log_ok)
    std::fprintf(stderr, "sketchd: %s: writing the log failed\n", e.o.log_path.c_str());
}

namespace {

// How far it got: what --resume continues from.
rt::ProgressFigures progress_figures(const RunEnd& e) {
  rt::ProgressFigures p = e.recorded;  // how far, with the stroke the pen left
  p.plan_hash = e.rp.plan_hash;
  p.config_hash = e.rp.config_hash;
  p.strokes = e.rp.strokes;
  p.paused_s = e.progress.paused_s;
  p.pauses = e.progress.pauses;
  p.changes = e.progress.changes;
  p.changed_s = e.progress.changed_s;
  p.stopped_at_change = e.progress.at_change;
  p.dry_run = e.o.dry_run;
  p.resumed_from_stroke = e.rp.stroke_base;
  return p;
}

}  // namespace

int write_run_stats(const RunEnd& e) {
  if (e.o.stats_path.empty()) return 0;
  // The timing, then what the run was and how it ended.
  const rt::TrackingStats& tr = e.writer.tracking();
  const rt::ThermalStats& th = e.writer.thermal();
  rt::RunStats st;
  st.timing = rt::TimingFigures::of(e.timing);
  st.reason = rt::to_string(e.reason);
  st.exit_code = e.exit_code();
  st.startup_gap_ms = static_cast<double>(e.run.startup_gap_ns) * 1e-6;
  st.tracking_rms_mm = tr.rms_m() * 1e3;
  st.tracking_max_mm = tr.max_m * 1e3;
  if (th.joint >= 0) {
    rt::TemperatureFigures& t = st.temperature.emplace();
    t.hottest_joint = e.cfg.joints[static_cast<std::size_t>(th.joint)].name;
    t.max_c = th.max_c;
    t.max_status = th.max_status;
    if (th.first_hot_t_s >= 0) t.first_hot_s = th.first_hot_t_s;
  }
  if (e.o.touch_off) {
    rt::TouchOffFigures& t = st.touch_off.emplace();
    t.configured_height_m = e.cfg.table.drawing_height_m;
    for (std::size_t i = 0; i < e.controller.probes_done(); ++i) {
      const rt::ProbeResult& pr = e.controller.probe_result(i);
      t.points.push_back({pr.x_m, pr.y_m, pr.found, pr.z_m, pr.baseline_m});
    }
    if (e.touch.all_found) t.height_m = e.touch.mean_m;
  } else {
    st.progress = progress_figures(e);
  }
  st.log_dropped = e.run.loop.log_dropped;
  st.log_rows = e.writer.written();
  st.log_writer = e.writer.placement();
  st.deactivated = static_cast<bool>(e.run.deactivated);
  st.backend.name = std::string(e.backend.name());
  st.backend.pacing = hal::to_string(e.backend.pacing());
  st.backend.fault = e.run.backend.fault;
  st.backend.counters = e.run.backend.counters;
  st.config = e.o.config_path;
  st.plan = e.o.plan_path;
  if (const Result<> w = write_file_atomically(e.o.stats_path, st.to_json()); !w) {
    std::fprintf(stderr, "sketchd: %s\n", w.error().c_str());
    return 1;
  }
  return 0;
}

int write_touch_off_height(const RunEnd& e) {
  const int exit_with = e.exit_code();
  const std::string& path = e.o.config_path;
  if (!e.touch.all_found || exit_with != 0) {
    std::fprintf(stderr, "sketchd: --write: %s not changed: the touch-off did not finish\n",
                 path.c_str());
    return exit_with != 0 ? exit_with : 1;
  }
  char value[32];
  std::snprintf(value, sizeof value, "%.5f", e.touch.mean_m);
  auto edited = set_yaml_scalar(read_file(path), "table", "drawing_height_m", value);
  if (!edited) {
    std::fprintf(stderr, "sketchd: --write: %s not changed: %s\n", path.c_str(),
                 edited.error().c_str());
    return 1;
  }
  if (const std::string why = write_setup_checked(path, *edited); !why.empty()) {
    std::fprintf(stderr, "sketchd: --write: %s not changed: %s", path.c_str(), why.c_str());
    return 1;
  }
  std::printf("sketchd: %s: table.drawing_height_m set to %s\n", path.c_str(), value);
  return 0;
}

void print_left(const RunEnd& e) {
  if (e.recorded.finished || e.o.touch_off) return;
  std::printf("sketchd: %d of %d strokes drawn whole", e.recorded.completed_strokes, e.rp.strokes);
  if (e.recorded.in_stroke)
    std::printf("; stroke %d left on the way", e.recorded.completed_strokes + 1);
  std::printf("%s\n", e.o.stats_path.empty()
                          ? " (give --stats to be able to --resume)"
                          : ("; continue with --resume " + e.o.stats_path).c_str());
}

}  // namespace sketchbot::tools
