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

std::string_view sketchd_usage() {
  return "usage: sketchd --config FILE --check\n"
         "       sketchd --config FILE --touch-off [--at X,Y]... [--write] [--log L] [--stats S]\n"
         "       sketchd --config FILE --plan PLAN [--check] [--log LOG.csv] [--stats S.json]\n"
         "               [--clock real|virtual] [--cycles N] [--dry-run] [--resume S.json]\n"
         "\n"
         "The sketchbot controller process: loads the robot set-up and a stroke plan, checks\n"
         "every point of the plan before anything moves (IK, joint limits, joint speeds), then\n"
         "draws it with the hard loop over the configured backend.\n"
         "\n"
         "  --config FILE   robot set-up (YAML, docs/config-format.md)\n"
         "  --plan PLAN     stroke plan (YAML, docs/plan-format.md)\n"
         "  --check         validate only: the config, and with --plan the preflight; exit\n"
         "  --log LOG.csv   write the execution log (one line per cycle)\n"
         "  --stats S.json  write the loop timing statistics as JSON\n"
         "  --clock C       real (wall-clock periods) or virtual (lock-step with the simulated\n"
         "                  backend, as fast as it computes); default: the config's loop.clock\n"
         "  --cycles N      stop after N cycles (controlled stop)\n"
         "  --dry-run       draw the whole plan one pen lift above the paper: reach, timing and\n"
         "                  clearances on the robot before ink is spent\n"
         "  --resume S.json continue a stopped drawing where the run that wrote these stats\n"
         "                  left it (the same plan and set-up files, checked by their hashes)\n"
         "  --view PORT     serve a live page of the drawing on http://127.0.0.1:PORT/ (0: a\n"
         "                  free port, printed): the plan, the pen's path, progress, the state\n"
         "  --touch-off     find the paper: lower the pen slowly at each --at point (default:\n"
         "                  the drawing region's centre) until it meets the paper, and report\n"
         "                  the height found against table.drawing_height_m\n"
         "  --at X,Y        a touch-off point, table frame, metres (up to 8)\n"
         "  --write         with --touch-off: set table.drawing_height_m in FILE to the mean\n"
         "                  height found (the file's comments are kept)\n"
         "  --help          this text\n"
         "  --version       print the version\n"
         "\n"
         "Progress (stroke k/n, percent, ETA) is drawn on stderr when it is a terminal.\n"
         "Pause: SIGUSR1, or p or space on that terminal, slows the pen to rest, lifts it\n"
         "there and holds the arm; the same again lowers it there and goes on. Ctrl-Z (SIGTSTP)\n"
         "pauses too, and never stops the process. SIGINT, SIGTERM, SIGHUP and SIGQUIT are a\n"
         "controlled stop; SIGPIPE, SIGTTIN and SIGTTOU are ignored. The stats record how far a\n"
         "drawing got, for --resume.\n"
         "Exit codes: 0 drawn (or checked), 1 invalid config or plan, or a failed preflight or\n"
         "start-up, 2 usage error, 3 stopped by a signal, 4 backend fault, 5 feedback\n"
         "timeout, 6 non-finite value, 7 joint limit, 8 tracking error, 9 loop overruns or a\n"
         "freeze of 0.5 s or more (SIGSTOP, a debugger),\n"
         "10 IK failure, 12 a touch-off found no paper within its travel,\n"
         "11 the backend could not confirm its deactivation (the actuators may\n"
         "still be energised: this wins over every other code). Every stop ends with the pen\n"
         "lifted (when it can be), the arm held, then the actuators' stiffness off.\n";
}

namespace {

std::optional<std::string> parse_view(std::optional<std::string_view> v, SketchdOptions& o) {
  const std::string s = v ? std::string(*v) : std::string();
  char* end = nullptr;
  const long port = std::strtol(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || port < 0 || port > 65535)
    return "--view needs a port number (0 to 65535; 0: any free port)";
  o.view_port = static_cast<int>(port);
  return std::nullopt;
}

std::optional<std::string> parse_at(std::optional<std::string_view> v, SketchdOptions& o) {
  const std::string s = v ? std::string(*v) : std::string();
  char* end = nullptr;
  const double x = std::strtod(s.c_str(), &end);
  double y = 0;
  bool good = !s.empty() && end != s.c_str() && *end == ',';
  if (good) {
    const char* y0 = end + 1;
    y = std::strtod(y0, &end);
    good = end != y0 && *end == '\0' && std::isfinite(x) && std::isfinite(y);
  }
  if (!good) return "--at needs X,Y in metres (table frame), e.g. --at 0.06,0.04; got '" + s + "'";
  if (o.touch_points_m.size() >= 8) return "--at: at most 8 touch-off points";
  o.touch_points_m.push_back({x, y});
  return std::nullopt;
}

std::optional<std::string> parse_cycles(std::optional<std::string_view> v, SketchdOptions& o) {
  char* end = nullptr;
  const std::string s = v ? std::string(*v) : std::string();
  const unsigned long long n = std::strtoull(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || n == 0) return "--cycles needs a whole number > 0";
  o.cycles = n;
  return std::nullopt;
}

// What the options cannot be together.
Result<> check_combination(const SketchdOptions& o) {
  if (o.touch_off) {
    if (!o.plan_path.empty() || !o.resume_path.empty() || o.dry_run || o.check_only)
      return fail(
          "--touch-off finds the paper: it takes no --plan, --resume, --dry-run or --check");
    return ok();
  }
  if (!o.touch_points_m.empty() || o.write) return fail("--at and --write go with --touch-off");
  if (!o.check_only && o.plan_path.empty())
    return fail("--plan PLAN is required to draw (or give --check)");
  return ok();
}

}  // namespace

Result<SketchdOptions> parse_sketchd_args(std::span<const std::string_view> args) {
  SketchdOptions o;
  bool have_config = false;
  for (std::size_t i = 0; i < args.size(); ++i) {
    std::string_view a = args[i];
    std::string_view value;
    bool inline_value = false;
    if (auto eq = a.find('='); a.starts_with("--") && eq != std::string_view::npos) {
      value = a.substr(eq + 1);
      a = a.substr(0, eq);
      inline_value = true;
    }
    auto take_value = [&]() -> std::optional<std::string_view> {
      if (inline_value) return value;
      if (i + 1 >= args.size()) return std::nullopt;
      return args[++i];
    };
    auto file = [&](const char* name, std::string& out) -> std::optional<std::string> {
      auto v = take_value();
      if (!v || v->empty()) return std::string(name) + " needs a file name";
      out = std::string(*v);
      return std::nullopt;
    };
    std::optional<std::string> err;
    if (a == "--help" || a == "-h") {
      o.help = true;
    } else if (a == "--version") {
      o.version = true;
    } else if (a == "--check") {
      o.check_only = true;
    } else if (a == "--dry-run") {
      o.dry_run = true;
    } else if (a == "--resume") {
      err = file("--resume", o.resume_path);
    } else if (a == "--view") {
      err = parse_view(take_value(), o);
    } else if (a == "--touch-off") {
      o.touch_off = true;
    } else if (a == "--write") {
      o.write = true;
    } else if (a == "--at") {
      err = parse_at(take_value(), o);
    } else if (a == "--config") {
      err = file("--config", o.config_path);
      have_config = !err;
    } else if (a == "--plan") {
      err = file("--plan", o.plan_path);
    } else if (a == "--log") {
      err = file("--log", o.log_path);
    } else if (a == "--stats") {
      err = file("--stats", o.stats_path);
    } else if (a == "--clock") {
      auto v = take_value();
      if (v && *v == "real") {
        o.real_clock = true;
      } else if (v && *v == "virtual") {
        o.real_clock = false;
      } else {
        err = "--clock needs 'real' or 'virtual'";
      }
    } else if (a == "--cycles") {
      err = parse_cycles(take_value(), o);
    } else {
      return fail("unknown argument '" + std::string(args[i]) + "' (see --help)");
    }
    if (err) return fail(*err);
  }
  if (o.help || o.version) return o;
  if (!have_config) return fail("--config FILE is required");
  if (Result<> c = check_combination(o); !c) return Error{c.error()};
  return o;
}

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

// The fault the backend says stopped it, if any.
void print_fault(const hal::BackendReport& r) {
  if (!r.fault.empty()) std::printf("sketchd: backend: %s\n", r.fault.c_str());
}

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
  writer.set_observer([page](const motion::LogRecord& r) { page->observe(r); });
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
  rt::LogWriter writer(ring, names);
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
    std::fputs(sketchd_usage().data(), stdout);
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
