// sketchd's run: the plan job and checks, bring-up, the session around the hard loop, and the
// report (sketchd_cli.hpp). The signals and the terminal's pause key are here too.
#include "sketchd/sketchd_cli.hpp"

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <thread>

#include <poll.h>
#include <termios.h>

#include "common/bring_up.hpp"
#include "common/cli_support.hpp"
#include "common/yaml_edit.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/preflight.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/log_writer.hpp"
#include "sketchbot/rt/loop.hpp"
#include "sketchbot/rt/run_stats.hpp"
#include "sketchbot/rt/session.hpp"
#include "sketchd/live_view.hpp"
#include "sketchd/resume.hpp"
#include "sketchd/run_plan.hpp"
#include "sketchd/run_report.hpp"

namespace sketchbot::tools {

namespace {

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) {
  g_stop.store(true, std::memory_order_relaxed);
}
std::atomic<bool> g_pause{false};
extern "C" void on_pause_signal(int) {
  // One atomic read-modify-write: a key and a signal at once cannot both be lost.
  bool was = g_pause.load(std::memory_order_relaxed);
  while (!g_pause.compare_exchange_weak(was, !was, std::memory_order_relaxed)) {
  }
}
// Ctrl-Z (SIGTSTP): a pause, not a job-control stop that would freeze the arm mid-stroke.
extern "C" void on_tstp_signal(int) {
  g_pause.store(true, std::memory_order_relaxed);
}

}  // namespace

void toggle_pause() noexcept {
  on_pause_signal(0);
}

void request_stop() noexcept {
  g_stop.store(true, std::memory_order_relaxed);
}

namespace {

// p or space on the controlling terminal toggles the pause: a thread outside the loop reads
// stdin unbuffered (no echo; Ctrl-C still signals) while it is a terminal, and restores it.
class KeyPause {
 public:
  KeyPause() {
    if (isatty(0) != 1 || isatty(2) != 1 || tcgetattr(0, &saved_) != 0) return;
    termios raw = saved_;
    raw.c_lflag &= ~static_cast<tcflag_t>(ICANON | ECHO);
    raw.c_cc[VMIN] = 0;
    raw.c_cc[VTIME] = 0;
    if (tcsetattr(0, TCSANOW, &raw) != 0) return;
    active_ = true;
    thread_ = std::thread([this] {
      while (!done_.load(std::memory_order_relaxed)) {
        pollfd p{0, POLLIN, 0};
        if (poll(&p, 1, 100) <= 0) continue;
        char c = 0;
        if (::read(0, &c, 1) == 1 && (c == 'p' || c == ' ')) on_pause_signal(0);
      }
    });
  }
  KeyPause(const KeyPause&) = delete;
  KeyPause& operator=(const KeyPause&) = delete;
  ~KeyPause() { stop(); }
  void stop() {
    if (!active_) return;
    done_.store(true, std::memory_order_relaxed);
    thread_.join();
    tcsetattr(0, TCSANOW, &saved_);
    active_ = false;
  }

 private:
  termios saved_{};
  bool active_ = false;
  std::atomic<bool> done_{false};
  std::thread thread_;
};

constexpr const char* kNotDeactivated =
    "sketchd: the backend did not confirm its deactivation: the actuators may still be "
    "energised (exit 11)\n";

}  // namespace

namespace {

// The live page (--view): fed by the log writer's thread, never by the loop. 0, or the exit code.
#ifdef SKETCHBOT_HAVE_VIEW
int start_view(int port, const motion::Plan& plan, rt::LogWriter& writer,
               std::unique_ptr<LiveView>& view) {
  auto v = LiveView::start(port, plan, 0.0);
  if (!v) {
    std::fprintf(stderr, "sketchd: %s\n", v.error().c_str());
    return 1;
  }
  view = std::move(*v);
  LiveView* page = view.get();
  writer.set_observer([page, also = writer.observer()](const motion::LogRecord& r) {
    page->observe(r);
    if (also) also(r);
  });
  std::printf("sketchd: live view on http://127.0.0.1:%d/\n", view->port());
  std::fflush(stdout);
  return 0;
}
#endif

rt::LoopOptions loop_options(const config::RobotConfig& cfg, const SketchdOptions& o) {
  rt::LoopOptions lo;
  lo.period_ns = static_cast<std::int64_t>(cfg.loop.period_s * 1e9 + 0.5);
  lo.overrun_fault_after = cfg.loop.overrun.fault_after;
  lo.overrun_window_cycles = cfg.loop.overrun.window_cycles;
  lo.max_cycles = o.cycles;  // then a controlled stop, as for a signal
  lo.pause = &g_pause;
  return lo;
}

// Output folders are created; the files themselves appear only when complete.
int create_output_folders(const SketchdOptions& o) {
  for (const std::string* out : {&o.log_path, &o.stats_path}) {
    const std::filesystem::path parent = std::filesystem::path(*out).parent_path();
    std::error_code ec;
    if (!out->empty() && !parent.empty()) std::filesystem::create_directories(parent, ec);
    if (ec) {
      std::fprintf(stderr, "sketchd: %s: cannot create the folder: %s\n", out->c_str(),
                   ec.message().c_str());
      return 1;
    }
  }
  return 0;
}

// The run that did not start: nothing moved, or the arm may still be energised.
int report_no_run(const rt::SessionResult& run, rt::LogWriter& writer) {
  writer.discard();
  std::fprintf(stderr, "sketchd: %s\n", run.startup.error().c_str());
  print_fault(run.backend);
  if (!run.deactivated) {
    std::fprintf(stderr, "sketchd: %s\n%s", run.deactivated.error().c_str(), kNotDeactivated);
    return kExitNotDeactivated;
  }
  return 1;
}

// What a stop for the operator says, from the log writer's thread (never the loop's): the
// pen the next stroke wants, or a refill, and how to go on; then that it goes on.
class StopNotice {
 public:
  explicit StopNotice(const motion::Plan& full) : full_(full) {}
  // The writer's progress line names the pens, and its records come here.
  void attach(rt::LogWriter& writer) {
    if (!full_.pens.empty()) {
      std::vector<std::string> pens;
      for (const motion::Stroke& s : full_.strokes) pens.push_back(full_.pen_label(s.pen));
      writer.set_stroke_pens(std::move(pens));
    }
    writer.set_observer([this](const motion::LogRecord& r) { observe(r); });
  }
  void observe(const motion::LogRecord& r) {
    if (r.button == 1) {
      std::fprintf(
          stderr, "\nsketchd: %.2f s: the robot's button: %s\n", r.t_s,
          r.phase == motion::Phase::change || r.phase == motion::Phase::pause ? "go on" : "pause");
    } else if (r.button == 2) {
      std::fprintf(stderr, "\nsketchd: %.2f s: the robot's button held 2 s: controlled stop\n",
                   r.t_s);
    }
    const bool at = r.phase == motion::Phase::change;
    if (at && !at_) {
      const int done = r.stroke, next = r.stroke + 1;
      const int n = static_cast<int>(full_.strokes.size());
      const bool refill = done >= 0 && next < n &&
                          full_.strokes[static_cast<std::size_t>(next)].pen ==
                              full_.strokes[static_cast<std::size_t>(done)].pen;
      const std::string pen =
          next >= 0 && next < n ? full_.pen_label(full_.strokes[static_cast<std::size_t>(next)].pen)
                                : full_.pen_label(0);
      std::fprintf(stderr,
                   "\nsketchd: %s after stroke %d of %d: the arm parks; %s, then go on: p or "
                   "space, SIGUSR1, the live page's button or the robot's head or chest button\n",
                   refill ? "refill" : "pen change", done + 1, n,
                   (refill ? "refill " + pen : "put in " + pen).c_str());
    } else if (!at && at_ && r.phase != motion::Phase::finished) {
      std::fprintf(stderr, "sketchd: going on at stroke %d\n", r.stroke + 2);
    }
    at_ = at;
  }

 private:
  const motion::Plan& full_;
  bool at_ = false;
};

// Bring-up, the session around the hard loop, and the report.
int draw(const SketchdOptions& options, const hal::backends::Setup& setup, RunPlan& rp,
         const rt::ControllerModel& model) {
  const config::RobotConfig* cfg = &setup.robot;
  // The backend on the chosen clock: virtual (lock-step) or the real monotonic one.
  BringUp up(options.real_clock.value_or(cfg->loop.clock != config::ClockMode::virtual_clock));
  if (int rc = up.make_backend(setup, "sketchd")) return rc;
  hal::Backend& backend = up.backend();
  // A signal from here on is a controlled stop: the handlers are in place before activate().
  g_pause.store(false, std::memory_order_relaxed);
  BringUp::install_signals(on_stop_signal, on_tstp_signal, on_pause_signal);
  KeyPause keys;  // p or space on the terminal toggles the pause

  core::SpscRing<motion::LogRecord> ring(8192);
  std::vector<std::string> names;
  for (const auto& j : cfg->joints) names.push_back(j.name);
  rt::Controller controller(model, *rp.geometry, *rp.path, backend.command_interface(),
                            rp.stroke_base);
  if (options.touch_off) controller.set_probe(rp.probe);
  if (Result<> s = controller.set_stops(rp.stops); !s) {
    std::fprintf(stderr, "sketchd: %s\n", s.error().c_str());
    return 1;
  }
  rt::LogWriter writer(ring, names);
  StopNotice notice(rp.full);
  notice.attach(writer);
#ifdef SKETCHBOT_HAVE_VIEW
  std::unique_ptr<LiveView> view;
  if (options.view_port >= 0)
    if (int rc = start_view(options.view_port, rp.full, writer, view)) return rc;
#else
  if (options.view_port >= 0) {
    std::fprintf(stderr,
                 "sketchd: --view: this sketchd was built without the live view "
                 "(SKETCHBOT_WITH_VIEW, libcpp-httplib-dev)\n");
    return 2;
  }
#endif
  rt::LoopTiming timing;
  const rt::LoopOptions lo = loop_options(*cfg, options);
  // The virtual clock has no deadlines: its loop runs at normal priority (it waits for the log
  // writer by yielding, which a SCHED_FIFO thread would not do).
  config::LoopConfig loop_config = cfg->loop;
  if (!up.real()) loop_config.priority = 0;
  rt::SessionSteps steps;
  // Before activate(): what the backend went on without (a drive lacking an object it can do
  // without), said before the arm moves; then the log and its thread, so that nothing slow
  // lies between activate() and the first cycle.
  steps.prepare = [&]() -> Result<> {
    for (const std::string& w : backend.report().warnings)
      std::fprintf(stderr, "sketchd: warning: %s\n", w.c_str());
    return writer.open(options.log_path, isatty(2) == 1, rp.strokes, 0.0, cfg->loop.cpu);
  };
  steps.realtime_applied = [](const rt::RealtimeReport& r) {
    for (const std::string& w : r.warnings)
      std::fprintf(stderr, "sketchd: warning: %s\n", w.c_str());
  };
  steps.started = [&]() -> Result<> {
#ifdef SKETCHBOT_HAVE_VIEW
    if (view) view->set_total(controller.total_time_s());
#endif
    writer.set_total(controller.total_time_s());
    return ok();
  };
  const rt::SessionResult run = rt::run_session(
      {backend, up.clock(), loop_config, lo, controller, timing, &ring, g_stop}, steps);
  if (!run.ran) return report_no_run(run, writer);
  keys.stop();
  const bool log_ok = writer.close();
  const rt::Progress progress = controller.progress();
  rt::StopReason reason = controller.reason();
  if (run.loop.hit_cycle_limit && reason == rt::StopReason::signal && !g_stop)
    reason = rt::StopReason::cycle_limit;
  const RunEnd end{
      options, *cfg, rp, run, controller, timing, writer, backend, reason, log_ok,
      // In the original plan's numbers, a resumed run's seam kept (what --resume reads next).
      recorded_progress(progress, rp.stroke_base, rp.resumed_point_offset,
                        rp.resumed ? &*rp.resumed : nullptr),
      progress,
      options.touch_off ? summarize_touch_off(controller, rp.probe, *cfg) : TouchOffSummary{}};
  print_run_end(end);
  if (int rc = write_run_stats(end)) return rc;
  const int exit_with = end.exit_code();
  if (rt::exit_code(reason) != 0)
    std::fprintf(stderr, "sketchd: stopped: %s\n", controller.describe().c_str());
#ifdef SKETCHBOT_HAVE_VIEW
  if (view) {
    const int code = rt::exit_code(reason);
    view->finish(code == 0 ? "done" : "stopped: " + controller.describe());
    // The pages polling get the end before the server goes.
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
  }
#endif
  if (options.touch_off && options.write)
    if (int rc = write_touch_off_height(end)) return rc;
  print_left(end);
  if (!run.deactivated) std::fputs(kNotDeactivated, stderr);
  return exit_with;
}

}  // namespace

int run_sketchd(const SketchdOptions& options) {
  if (options.help) {
    std::fputs(sketchd_usage().c_str(), stdout);
    return 0;
  }
  if (options.version) {
    std::puts("sketchd " SKETCHBOT_VERSION);
    return 0;
  }
  auto setup = load_setup_or_report(options.config_path);
  if (!setup) return 1;
  const config::RobotConfig& cfg = setup->robot;
  if (options.plan_path.empty() && !options.touch_off) {
    std::printf("%s\n", hal::backends::summary(*setup).c_str());
    return 0;
  }
  RunPlan rp;
  if (int rc = prepare_run_plan(options, cfg, rp)) return rc;
  if (int rc = check_run_plan(options, cfg, rp)) return rc;
  if (options.check_only) return 0;
  if (int rc = create_output_folders(options)) return rc;
  auto model = rt::ControllerModel::from(cfg);
  if (!model) {
    std::fprintf(stderr, "%s: %s\n", cfg.source_file.c_str(), model.error().c_str());
    return 1;
  }
  return draw(options, *setup, rp, *model);
}

}  // namespace sketchbot::tools
