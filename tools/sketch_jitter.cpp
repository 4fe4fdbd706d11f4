// sketch-jitter: the real loop on the real clock, for timing figures.
#include <atomic>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <string_view>
#include <vector>

#include "common/bring_up.hpp"
#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "common/latency_plot.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/session.hpp"

namespace {

using namespace sketchbot;

constexpr const char* kHead =
    "usage: sketch-jitter --config FILE [--cycles N] [--no-backend] [--stats S.json]\n"
    "                     [--priority P] [--cpu C] [--mlock] [--plot OUT.svg]\n"
    "                     [--overlay LABEL=HISTOGRAM]...\n"
    "\n"
    "Runs sketchd's hard loop on the real clock with the config's loop settings (period,\n"
    "SCHED_FIFO priority, CPU, memory locking) for N cycles, drawing rectangles in the middle\n"
    "of the table region, and prints the loop's timing summary: wake-up latency (wake-up time\n"
    "minus deadline) and compute (wake-up to commands written), min / avg / p50 / p99 / p99.9 /\n"
    "max in microseconds, overruns. Compare with cyclictest at the same priority "
    "(docs/jitter.md).\n"
    "\n";

constexpr const char* kTail =
    "\n"
    "Exit codes: 0 ok, 1 bad config or start-up (real-time settings refused under 'refuse'),\n"
    "2 usage error, 3 interrupted.\n";

std::atomic<bool> g_stop{false};
extern "C" void on_signal(int) {
  g_stop.store(true);
}

int usage_error(const std::string& m) {
  std::fprintf(stderr, "sketch-jitter: %s\n", m.c_str());
  return 2;
}

// The run's histograms (and any overlays) as the --plot picture.
std::string latency_plot(const rt::LoopTiming& timing, std::uint64_t cycles,
                         std::string_view backend, std::vector<tools::LatencySeries> overlays) {
  tools::LatencyPlot plot;
  plot.period_us = static_cast<double>(timing.period_ns) / 1e3;
  char title[160];
  std::snprintf(title, sizeof title,
                "sketch-jitter: %llu cycles of %.3g ms, %s clock, backend %.*s",
                static_cast<unsigned long long>(cycles), plot.period_us / 1e3, timing.clock_name(),
                static_cast<int>(backend.size()), backend.data());
  plot.title = title;
  auto series = [](std::string label, const rt::Histogram& hist) {
    tools::LatencySeries s;
    s.label = std::move(label);
    s.counts.assign(hist.bins().begin(), hist.bins().end() - 1);  // the overflow bin has no µs
    s.min_us = static_cast<double>(hist.min_ns()) / 1e3;
    s.p50_us = hist.percentile_us(0.5);
    s.p99_us = hist.percentile_us(0.99);
    s.max_us = static_cast<double>(hist.max_ns()) / 1e3;
    return s;
  };
  if (timing.wake_latency.count() > 0) {
    plot.series.push_back(series("wake-up latency", timing.wake_latency));
  }
  plot.series.push_back(series("compute (wake-up to commands written)", timing.compute));
  for (auto& s : overlays) plot.series.push_back(std::move(s));
  // A wake-up later than this leaves the cycle less than its p99 compute time: an overrun.
  plot.overrun_threshold_us = plot.period_us - timing.compute.percentile_us(0.99);
  return tools::latency_plot_svg(plot);
}

struct JitterArgs {
  std::string config_path, stats_path, plot_path;
  std::vector<std::string> overlay_specs;  ///< LABEL=FILE, read after the command line
  std::vector<tools::LatencySeries> overlays;
  long long cycles = 6000;
  bool backend_on = true;
  bool mlock = false;
  int priority = -1, cpu = -2;
};

// The command line, declared once; -1 to go on, else the exit code.
int parse_jitter_args(int argc, char** argv, JitterArgs& j) {
  bool help = false;
  tools::Flags flags(kHead, kTail);
  flags
      .add("--config", "FILE",
           "robot set-up; its backend is used (a virtual loop.clock is overridden)",
           tools::text(j.config_path))
      .add("--cycles", "N", "cycles to run (default 6000: one minute at 100 Hz)",
           tools::integer(j.cycles, 1, 1'000'000'000))
      .on("--no-backend",
          "the mock backend (ideal actuators, always at the reference): timing of the loop and "
          "the controller alone",
          j.backend_on, false)
      .add("--stats", "FILE", "the statistics as JSON", tools::text(j.stats_path))
      .add("--plot", "FILE",
           "the latency histograms as an SVG picture: log counts against log us, min / p50 / "
           "p99 / max marked, the period and the overrun threshold",
           tools::text(j.plot_path))
      .add("--overlay", "L=F",
           "also plot the histogram of `cyclictest -h N` saved in F, labelled L",
           [&j](std::string_view v) -> Result<> {
             const auto eq = v.find('=');
             if (eq == std::string_view::npos || eq == 0 || eq + 1 == v.size())
               return fail("LABEL=FILE");
             j.overlay_specs.emplace_back(v);
             return ok();
           })
      .add("--priority", "P", "override loop.priority (SCHED_FIFO 1..99; 0 = normal scheduling)",
           tools::integer(j.priority, 0, 99))
      .add("--cpu", "C", "override loop.cpu (-1 = not pinned)", tools::integer(j.cpu, -1, 1023))
      .on("--mlock", "override loop.lock_memory to true", j.mlock)
      .on("-h, --help", "this text", help);
  if (const int rc = tools::read_command_line(flags, {argv + 1, argv + argc}, help, tools::no_words,
                                              "sketch-jitter");
      rc >= 0)
    return rc;
  if (j.config_path.empty()) return usage_error("--config is required (see --help)");
  for (const std::string& v : j.overlay_specs) {
    const auto eq = v.find('=');
    auto h = tools::read_cyclictest_histogram(v.substr(eq + 1), v.substr(0, eq));
    if (!h) {
      std::fprintf(stderr, "sketch-jitter: %s\n", h.error().c_str());
      return 1;
    }
    j.overlays.push_back(std::move(*h));
  }
  return -1;
}

// Rectangles around the middle of the region, enough of them to outlast the run.
motion::Plan rectangles(const config::RobotConfig& cfg, long long cycles) {
  motion::Plan plan;
  plan.source_file = "(sketch-jitter rectangles)";
  const double cx = (cfg.table.x_min_m + cfg.table.x_max_m) / 2;
  const double cy = (cfg.table.y_min_m + cfg.table.y_max_m) / 2;
  const double w = (cfg.table.x_max_m - cfg.table.x_min_m) / 4;
  const double h = (cfg.table.y_max_m - cfg.table.y_min_m) / 4;
  const double lap_s = 4 * (w + h) / cfg.motion.draw_speed_m_s + 2;
  const auto laps = static_cast<int>(static_cast<double>(cycles) * cfg.loop.period_s / lap_s) + 2;
  for (int k = 0; k < laps; ++k) {
    motion::Stroke s;
    s.points_m = {
        {cx - w, cy - h}, {cx + w, cy - h}, {cx + w, cy + h}, {cx - w, cy + h}, {cx - w, cy - h}};
    plan.strokes.push_back(s);
  }
  return plan;
}

// The set-up's backend, or (--no-backend) a mock starting where the path does: the set-up's
// own mock settings where it is a mock, else an ideal mock of its joints.
int bring_up_backend(const JitterArgs& j, const hal::backends::Setup& setup,
                     const motion::PathGeometry& g, const motion::TimedPath& path,
                     const rt::ControllerModel& model, tools::BringUp& up) {
  if (j.backend_on) return up.make_backend(setup, "sketch-jitter");
  const auto* own = std::get_if<hal::mock::MockOptions>(&setup.backend);
  hal::mock::MockOptions mo = own != nullptr ? *own : hal::mock::mock_options(setup.robot);
  mo.hardware_pacing = false;
  kinematics::DrivenJoints q;
  if (motion::table_ik(g, path.start_m(), kinematics::DrivenJoints::Zero(), q) !=
      kinematics::IkStatus::ok) {
    std::fprintf(stderr, "sketch-jitter: the rectangles are out of reach\n");
    return 1;
  }
  for (std::size_t d = 0; d < 3; ++d)
    mo.initial_position_rad[static_cast<std::size_t>(model.driven[d])] = q[static_cast<int>(d)];
  return up.adopt(std::make_unique<hal::mock::MockBackend>(std::move(mo), up.clock()),
                  "sketch-jitter");
}

// The loop on the real clock for j.cycles; its timing printed, --stats and --plot written.
int measure(JitterArgs& j, const config::RobotConfig& cfg, const rt::ControllerModel& model,
            const motion::PathGeometry& g, const motion::TimedPath& path, tools::BringUp& up) {
  hal::Backend* backend = &up.backend();
  rt::Controller ctl(model, g, path, backend->command_interface());
  rt::LoopTiming timing;
  rt::LoopOptions o;
  o.period_ns = static_cast<std::int64_t>(cfg.loop.period_s * 1e9 + 0.5);
  o.max_cycles = static_cast<std::uint64_t>(j.cycles);
  o.overrun_fault_after = cfg.loop.overrun.fault_after;
  o.overrun_window_cycles = cfg.loop.overrun.window_cycles;
  tools::BringUp::install_signals(on_signal);
  rt::SessionSteps steps;
  steps.realtime_applied = [&](const rt::RealtimeReport& r) {
    for (const auto& w2 : r.warnings)
      std::fprintf(stderr, "sketch-jitter: warning: %s\n", w2.c_str());
    std::printf("sketch-jitter: %lld cycles of %.3f ms, backend %s, %s\n", j.cycles,
                cfg.loop.period_s * 1e3, std::string(backend->name()).c_str(),
                r.applied.empty() ? "no real-time settings applied" : "");
    for (const auto& a : r.applied) std::printf("  %s\n", a.c_str());
  };
  const rt::SessionResult run =
      rt::run_session({*backend, up.clock(), cfg.loop, o, ctl, timing, nullptr, g_stop}, steps);
  if (!run.ran) {
    std::fprintf(stderr, "sketch-jitter: %s\n", run.startup.error().c_str());
    if (!run.deactivated)
      std::fprintf(stderr, "sketch-jitter: %s\n", run.deactivated.error().c_str());
    return 1;
  }
  const rt::LoopResult& res = run.loop;
  std::fputs(timing.summary().c_str(), stdout);
  std::printf("stopped: %s after %llu cycles\n",
              res.hit_cycle_limit && !g_stop ? "cycle limit" : ctl.describe().c_str(),
              static_cast<unsigned long long>(res.cycles));
  if (!run.deactivated) {
    std::fprintf(stderr, "sketch-jitter: %s\n", run.deactivated.error().c_str());
    return 1;
  }
  if (!j.stats_path.empty()) {
    if (const Result<> wr = tools::write_file_atomically(j.stats_path, timing.json()); !wr) {
      std::fprintf(stderr, "sketch-jitter: %s\n", wr.error().c_str());
      return 1;
    }
  }
  if (!j.plot_path.empty()) {
    const std::string svg =
        latency_plot(timing, res.cycles, backend->name(), std::move(j.overlays));
    if (const Result<> wr = tools::write_file_atomically(j.plot_path, svg); !wr) {
      std::fprintf(stderr, "sketch-jitter: %s\n", wr.error().c_str());
      return 1;
    }
  }
  if (g_stop) return 3;
  return rt::exit_code(ctl.reason()) == 0 || (res.hit_cycle_limit) ? 0 : 1;
}

}  // namespace

int main(int argc, char** argv) {
  JitterArgs j;
  if (int rc = parse_jitter_args(argc, argv, j); rc >= 0) return rc;
  auto setup = tools::load_setup_or_report(j.config_path);
  if (!setup) return 1;
  config::RobotConfig* cfg = &setup->robot;
  cfg->loop.clock = config::ClockMode::real;
  if (j.priority >= 0) cfg->loop.priority = static_cast<int>(j.priority);
  if (j.cpu >= -1) cfg->loop.cpu = static_cast<int>(j.cpu);
  if (j.mlock) cfg->loop.lock_memory = true;
  auto g = motion::path_geometry(*cfg);
  if (!g) {
    std::fprintf(stderr, "sketch-jitter: %s\n", g.error().c_str());
    return 1;
  }
  auto model = rt::ControllerModel::from(*cfg);
  if (!model) {
    std::fprintf(stderr, "sketch-jitter: %s\n", model.error().c_str());
    return 1;
  }
  auto path = motion::TimedPath::build(rectangles(*cfg, j.cycles), cfg->motion, *g);
  if (!path) {
    std::fprintf(stderr, "sketch-jitter: %s\n", path.error().c_str());
    return 1;
  }
  tools::BringUp up(true);
  if (int rc = bring_up_backend(j, *setup, *g, *path, *model, up)) return rc;
  return measure(j, *cfg, *model, *g, *path, up);
}
