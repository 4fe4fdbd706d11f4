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
      auto v = take_value();
      const std::string s = v ? std::string(*v) : std::string();
      char* end = nullptr;
      const long port = std::strtol(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || port < 0 || port > 65535) {
        err = "--view needs a port number (0 to 65535; 0: any free port)";
      } else {
        o.view_port = static_cast<int>(port);
      }
    } else if (a == "--touch-off") {
      o.touch_off = true;
    } else if (a == "--write") {
      o.write = true;
    } else if (a == "--at") {
      auto v = take_value();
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
      if (!good) {
        err = "--at needs X,Y in metres (table frame), e.g. --at 0.06,0.04; got '" + s + "'";
      } else if (o.touch_points_m.size() >= 8) {
        err = "--at: at most 8 touch-off points";
      } else {
        o.touch_points_m.push_back({x, y});
      }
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
      auto v = take_value();
      char* end = nullptr;
      const std::string s = v ? std::string(*v) : std::string();
      const unsigned long long n = std::strtoull(s.c_str(), &end, 10);
      if (s.empty() || *end != '\0' || n == 0) {
        err = "--cycles needs a whole number > 0";
      } else {
        o.cycles = n;
      }
    } else {
      return fail("unknown argument '" + std::string(args[i]) + "' (see --help)");
    }
    if (err) return fail(*err);
  }
  if (o.help || o.version) return o;
  if (!have_config) return fail("--config FILE is required");
  if (o.touch_off) {
    if (!o.plan_path.empty() || !o.resume_path.empty() || o.dry_run || o.check_only) {
      return fail(
          "--touch-off finds the paper: it takes no --plan, --resume, --dry-run or --check");
    }
    return o;
  }
  if (!o.touch_points_m.empty() || o.write) return fail("--at and --write go with --touch-off");
  if (!o.check_only && o.plan_path.empty()) {
    return fail("--plan PLAN is required to draw (or give --check)");
  }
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

// The touch-off's points as a plan of dots (the path between them), and the probe options.
// No points given: the drawing region's centre.
motion::Plan touch_off_plan(const config::RobotConfig& cfg,
                            const std::vector<std::array<double, 2>>& points,
                            rt::ProbeOptions& probe) {
  std::vector<std::array<double, 2>> at = points;
  if (at.empty()) {
    at.push_back(
        {(cfg.table.x_min_m + cfg.table.x_max_m) / 2, (cfg.table.y_min_m + cfg.table.y_max_m) / 2});
  }
  motion::Plan plan;
  plan.source_file = "touch-off";
  probe.count = at.size();
  for (std::size_t i = 0; i < at.size(); ++i) {
    probe.xy_m[i] = at[i];
    motion::Stroke dot;
    dot.points_m = {at[i]};
    plan.strokes.push_back(dot);
  }
  return plan;
}

// Exit code when deactivate() failed: whatever stopped the run, the arm may still be energised.
constexpr int kExitNotDeactivated = 11;
constexpr const char* kNotDeactivated =
    "sketchd: the backend did not confirm its deactivation: the actuators may still be "
    "energised (exit 11)\n";

// The touch-off's contact test needs its history and its free air: the descent starts one
// lift above the configured paper, and its first kProbeFreeAirS must be off the paper, with
// 0.5 mm to spare for a paper higher than configured.
Result<> check_touch_off(const config::RobotConfig& cfg, const rt::ProbeOptions& probe) {
  char b[256];
  const double cycles = rt::Controller::kProbeFreeAirS / cfg.loop.period_s;
  if (cycles + 1 > static_cast<double>(rt::Controller::kProbeHistory)) {
    std::snprintf(b, sizeof b,
                  "loop.period_s %.4f s is too short for the touch-off: its contact test looks "
                  "back %.1f s, %.0f cycles, and holds %zu",
                  cfg.loop.period_s, rt::Controller::kProbeFreeAirS, cycles,
                  rt::Controller::kProbeHistory);
    return fail(b);
  }
  const double free_air_m = probe.speed_m_s * rt::Controller::kProbeFreeAirS + 0.0005;
  if (cfg.table.pen_up_lift_m < free_air_m) {
    std::snprintf(b, sizeof b,
                  "table.pen_up_lift_m %.1f mm is too low for the touch-off: it descends from "
                  "one lift above the paper and needs %.1f mm of free air (%.1f s at %.1f mm/s, "
                  "and 0.5 mm)",
                  cfg.table.pen_up_lift_m * 1e3, free_air_m * 1e3, rt::Controller::kProbeFreeAirS,
                  probe.speed_m_s * 1e3);
    return fail(b);
  }
  return ok();
}

// The fault the backend says stopped it, if any.
void print_fault(const hal::BackendReport& r) {
  if (!r.fault.empty()) std::printf("sketchd: backend: %s\n", r.fault.c_str());
}

}  // namespace

namespace {

// The touch-off's heights: each point's said, their mean and spread.
struct TouchOffSummary {
  bool all_found = false;
  double mean_m = 0, min_m = 0, max_m = 0;
};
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
  config::RobotConfig* cfg = &setup->robot;
  if (options.plan_path.empty() && !options.touch_off) {
    std::printf("%s\n", hal::backends::summary(*setup).c_str());
    return 0;
  }
  std::optional<motion::Plan> plan;
  rt::ProbeOptions probe;
  if (options.touch_off) {
    // The touch-off's path: its points as dots, one lift above the configured paper between.
    plan = touch_off_plan(*cfg, options.touch_points_m, probe);
    probe.travel_m_s = cfg->motion.travel_speed_m_s;
  } else {
    config::Diagnostics pdiag(options.plan_path);
    plan = motion::load_plan(options.plan_path, pdiag);
    if (!plan) {
      std::fputs(pdiag.format_all().c_str(), stderr);
      return 1;
    }
  }
  const std::string plan_hash = options.touch_off ? "" : file_hash(options.plan_path);
  const std::string config_hash = file_hash(options.config_path);
  const int plan_strokes = static_cast<int>(plan->strokes.size());
  const motion::Plan full_plan = *plan;  // what a live view shows, also when resuming
  int stroke_base = 0;
  int resumed_point_offset = 0;  // the trimmed first stroke's points in the original's numbers
  std::optional<ResumePoint> resumed;  // where the plan was cut, when resuming
  if (!options.resume_path.empty()) {
    auto at = read_resume(options.resume_path);
    if (!at) {
      std::fprintf(stderr, "sketchd: --resume: %s\n", at.error().c_str());
      return 1;
    }
    if (at->plan_hash != plan_hash) {
      std::fprintf(stderr,
                   "sketchd: --resume: %s was written for another plan (hash %s; %s is %s)\n",
                   options.resume_path.c_str(), at->plan_hash.c_str(), options.plan_path.c_str(),
                   plan_hash.c_str());
      return 1;
    }
    if (at->config_hash != config_hash) {
      std::fprintf(stderr,
                   "sketchd: --resume: %s was written with another set-up (hash %s; %s is %s)\n",
                   options.resume_path.c_str(), at->config_hash.c_str(),
                   options.config_path.c_str(), config_hash.c_str());
      return 1;
    }
    auto rest = remaining_plan(*plan, *at);
    if (!rest) {
      std::fprintf(stderr, "sketchd: --resume: %s: %s\n", options.resume_path.c_str(),
                   rest.error().c_str());
      return 1;
    }
    stroke_base = rest->first_stroke;
    if (stroke_base == at->completed) resumed_point_offset = rest->point_offset;
    resumed = *at;
    std::printf(
        "sketchd: resuming at stroke %d of %d (%.1f mm of it drawn before; the seam is %.3f mm "
        "off the stroke)\n",
        stroke_base + 1, plan_strokes, rest->drawn_m * 1e3, rest->seam_offset_m * 1e3);
    *plan = std::move(rest->plan);
  }
  auto geometry = motion::path_geometry(*cfg);
  if (!geometry) {
    std::fprintf(stderr, "%s: %s\n", cfg->source_file.c_str(), geometry.error().c_str());
    return 1;
  }
  if (options.dry_run) {
    // The whole plan one lift higher: strokes at the pen-up height, hops at twice it. Only the
    // path moves; the set-up (and a simulator's table) stays where it is.
    geometry->drawing_height_m += geometry->lift_m;
    std::printf("sketchd: dry run: every stroke %.1f mm above the paper, never touching it\n",
                geometry->lift_m * 1e3);
  }
  auto path = motion::TimedPath::build(*plan, cfg->motion, *geometry);
  if (!path) {
    std::fprintf(stderr, "%s: %s\n", plan->source_file.c_str(), path.error().c_str());
    return 1;
  }
  const auto pf = motion::preflight(*plan, *path, *geometry, cfg->loop.period_s);
  if (!pf) {
    std::fprintf(stderr, "sketchd: preflight failed: %s\n", pf.error().c_str());
    return 1;
  }
  if (options.touch_off) {
    if (Result<> r = check_touch_off(*cfg, probe); !r) {
      std::fprintf(stderr, "%s: %s\n", cfg->source_file.c_str(), r.error().c_str());
      return 1;
    }
    // The descent goes below the configured paper: every point must be reachable there too.
    for (std::size_t i = 0; i < probe.count; ++i) {
      const Eigen::Vector3d low(probe.xy_m[i][0], probe.xy_m[i][1],
                                geometry->drawing_height_m - probe.below_m);
      kinematics::DrivenJoints d, seed = kinematics::DrivenJoints::Zero();
      if (const auto st = motion::table_ik(*geometry, low, seed, d);
          st != kinematics::IkStatus::ok) {
        std::fprintf(stderr,
                     "sketchd: touch-off point %zu (x %.4f, y %.4f m) cannot be reached %.1f mm "
                     "below the configured paper: %s\n",
                     i + 1, low.x(), low.y(), probe.below_m * 1e3,
                     std::string(kinematics::message(st)).c_str());
        return 1;
      }
    }
  }
  if (!cfg->safety.rest_pose_rad.empty()) {
    const kinematics::JointLayout layout = cfg->layout();
    auto driven = [&](const std::vector<double>& q) {
      kinematics::DrivenJoints d;
      for (int k = 0; k < 3; ++k)
        d[k] = q[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
      return d;
    };
    std::vector<kinematics::DrivenJoints> via;
    for (const auto& w : cfg->safety.rest_via_rad) via.push_back(driven(w));
    if (auto r = motion::check_rest_moves(*plan, *path, *geometry, via,
                                          driven(cfg->safety.rest_pose_rad),
                                          cfg->table.y_min_m - config::kTableEdgeMarginM);
        !r) {
      std::fprintf(stderr, "sketchd: preflight failed: %s\n", r.error().c_str());
      return 1;
    }
  }
  char accel[64] = "";
  if (pf->peak_accel_ratio > 0)
    std::snprintf(accel, sizeof accel, ", acceleration %.0f %%", pf->peak_accel_ratio * 100);
  std::printf(
      "%s: %zu strokes, %zu points; path %.2f s, pen down %.1f mm, pen up %.1f mm; preflight ok "
      "(%zu samples, peak joint speed %.0f %% of its limit%s)\n",
      plan->source_file.c_str(), plan->strokes.size(), plan->point_count(), path->duration_s(),
      path->pen_down_length_m() * 1e3, path->pen_up_length_m() * 1e3, pf->samples,
      pf->peak_speed_ratio * 100, accel);
  if (options.check_only) return 0;
  // Output folders are created; the files themselves appear only when complete.
  for (const std::string* out : {&options.log_path, &options.stats_path}) {
    const std::filesystem::path parent = std::filesystem::path(*out).parent_path();
    std::error_code ec;
    if (!out->empty() && !parent.empty()) std::filesystem::create_directories(parent, ec);
    if (ec) {
      std::fprintf(stderr, "sketchd: %s: cannot create the folder: %s\n", out->c_str(),
                   ec.message().c_str());
      return 1;
    }
  }
  auto model = rt::ControllerModel::from(*cfg);
  if (!model) {
    std::fprintf(stderr, "%s: %s\n", cfg->source_file.c_str(), model.error().c_str());
    return 1;
  }

  // The backend on the chosen clock: virtual (lock-step) or the real monotonic one.
  const bool real =
      options.real_clock.value_or(cfg->loop.clock != config::ClockMode::virtual_clock);
  hal::MonotonicClock monotonic;
  hal::VirtualClock virtual_clock;
  hal::Clock& clock = real ? static_cast<hal::Clock&>(monotonic) : virtual_clock;
  auto backend = hal::backends::make_backend(*setup, clock);
  if (!backend) {
    std::fprintf(stderr, "sketchd: %s\n", backend.error().c_str());
    return 1;
  }
  if (!real && (*backend)->pacing() != hal::Pacing::lockstep &&
      (*backend)->pacing() != hal::Pacing::hardware) {
    std::fprintf(stderr,
                 "sketchd: --clock virtual needs the loopback backend on the in-process bus (or "
                 "the mock backend)\n");
    return 2;
  }
  // A signal from here on is a controlled stop: the handlers are in place before activate().
  g_pause.store(false, std::memory_order_relaxed);
  install_arm_signals(on_stop_signal, on_tstp_signal);
  struct sigaction pa {};
  sigemptyset(&pa.sa_mask);
  pa.sa_handler = on_pause_signal;
  pa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &pa, nullptr);
  KeyPause keys;  // p or space on the terminal toggles the pause

  core::SpscRing<motion::LogRecord> ring(8192);
  std::vector<std::string> names;
  for (const auto& j : cfg->joints) names.push_back(j.name);
  rt::Controller controller(*model, *geometry, *path, (*backend)->command_interface(), stroke_base);
  if (options.touch_off) controller.set_probe(probe);
  rt::LogWriter writer(ring, names);
  // The live page: fed by the log writer's thread, never by the loop.
#ifdef SKETCHBOT_HAVE_VIEW
  std::unique_ptr<LiveView> view;
#endif
  if (options.view_port >= 0) {
#ifdef SKETCHBOT_HAVE_VIEW
    auto v = LiveView::start(options.view_port, full_plan, 0.0);
    if (!v) {
      std::fprintf(stderr, "sketchd: %s\n", v.error().c_str());
      return 1;
    }
    view = std::move(*v);
    LiveView* page = view.get();
    writer.set_observer([page](const motion::LogRecord& r) { page->observe(r); });
    std::printf("sketchd: live view on http://127.0.0.1:%d/\n", view->port());
    std::fflush(stdout);
#else
    std::fprintf(stderr,
                 "sketchd: --view: this sketchd was built without the live view "
                 "(SKETCHBOT_WITH_VIEW, libcpp-httplib-dev)\n");
    return 2;
#endif
  }
  rt::LoopTiming timing;
  rt::LoopOptions lo;
  lo.period_ns = static_cast<std::int64_t>(cfg->loop.period_s * 1e9 + 0.5);
  lo.overrun_fault_after = cfg->loop.overrun.fault_after;
  lo.overrun_window_cycles = cfg->loop.overrun.window_cycles;
  lo.max_cycles = options.cycles;  // then a controlled stop, as for a signal
  lo.pause = &g_pause;
  // The virtual clock has no deadlines: its loop runs at normal priority (it waits for the log
  // writer by yielding, which a SCHED_FIFO thread would not do).
  config::LoopConfig loop_config = cfg->loop;
  if (!real) loop_config.priority = 0;
  rt::SessionSteps steps;
  // Before activate(): what the backend went on without (a drive lacking an object it can do
  // without), said before the arm moves; then the log and its thread, so that nothing slow
  // lies between activate() and the first cycle.
  steps.prepare = [&]() -> Result<> {
    for (const std::string& w : (*backend)->report().warnings)
      std::fprintf(stderr, "sketchd: warning: %s\n", w.c_str());
    return writer.open(options.log_path, isatty(2) == 1, plan_strokes, 0.0, cfg->loop.cpu);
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
      {**backend, clock, loop_config, lo, controller, timing, &ring, g_stop}, steps);
  if (!run.ran) {
    writer.discard();
    std::fprintf(stderr, "sketchd: %s\n", run.startup.error().c_str());
    print_fault(run.backend);
    if (!run.deactivated) {
      std::fprintf(stderr, "sketchd: %s\n%s", run.deactivated.error().c_str(), kNotDeactivated);
      return kExitNotDeactivated;
    }
    return 1;
  }
  keys.stop();
  const bool log_ok = writer.close();
  const rt::Progress progress = controller.progress();
  // In the original plan's numbers, a resumed run's seam kept (what --resume reads next).
  const ResumePoint recorded =
      recorded_progress(progress, stroke_base, resumed_point_offset, resumed ? &*resumed : nullptr);
  // The touch-off's heights: each point's, their mean and spread.
  const TouchOffSummary touch =
      options.touch_off ? summarize_touch_off(controller, probe, *cfg) : TouchOffSummary{};
  const rt::LoopResult& result = run.loop;
  rt::StopReason reason = controller.reason();
  if (result.hit_cycle_limit && reason == rt::StopReason::signal && !g_stop)
    reason = rt::StopReason::cycle_limit;
  std::printf(
      "sketchd: %s after %llu cycles (%.2f s of controller time)\n",
      reason == rt::StopReason::cycle_limit ? rt::to_string(reason) : controller.describe().c_str(),
      static_cast<unsigned long long>(result.cycles), result.controller_time_s);
  if (reason == rt::StopReason::backend_fault) print_fault(run.backend);
  std::fputs(timing.summary().c_str(), stdout);
  std::printf(
      "start-up: %.2f ms from activate() to the loop (the first read and the plan's "
      "start)\n",
      static_cast<double>(run.startup_gap_ns) * 1e-6);
  const rt::TrackingStats& tr = writer.tracking();
  std::printf("tracking (pen down, table frame): RMS %.3f mm, max %.3f mm over %llu samples\n",
              tr.rms_m() * 1e3, tr.max_m * 1e3,
              static_cast<unsigned long long>(tr.pen_down_samples));
  for (const std::string& line : run.backend.lines) std::printf("%s\n", line.c_str());
  const rt::ThermalStats& th = writer.thermal();
  if (th.joint >= 0) {
    std::printf("temperature: hottest %s at %.1f °C, status %d at most\n",
                cfg->joints[static_cast<std::size_t>(th.joint)].name.c_str(), th.max_c,
                th.max_status);
  }
  if (result.log_dropped > 0) {
    std::fprintf(stderr,
                 "sketchd: warning: %llu log records dropped (ring full): the log has gaps "
                 "(its cycle column shows where)\n",
                 static_cast<unsigned long long>(result.log_dropped));
  }
  if (!run.deactivated) std::fprintf(stderr, "sketchd: %s\n", run.deactivated.error().c_str());
  if (!log_ok)
    std::fprintf(stderr, "sketchd: %s: writing the log failed\n", options.log_path.c_str());
  // The process's exit code: a failed deactivation wins, then the stop's reason, then the log.
  const int code = rt::exit_code(reason);
  const int exit_with = !run.deactivated ? kExitNotDeactivated : code != 0 ? code : log_ok ? 0 : 1;
  if (!options.stats_path.empty()) {
    // The timing, then what the run was and how it ended.
    rt::RunStats st;
    st.timing = rt::TimingFigures::of(timing);
    st.reason = rt::to_string(reason);
    st.exit_code = exit_with;
    st.startup_gap_ms = static_cast<double>(run.startup_gap_ns) * 1e-6;
    st.tracking_rms_mm = tr.rms_m() * 1e3;
    st.tracking_max_mm = tr.max_m * 1e3;
    if (th.joint >= 0) {
      rt::TemperatureFigures& t = st.temperature.emplace();
      t.hottest_joint = cfg->joints[static_cast<std::size_t>(th.joint)].name;
      t.max_c = th.max_c;
      t.max_status = th.max_status;
      if (th.first_hot_t_s >= 0) t.first_hot_s = th.first_hot_t_s;
    }
    if (options.touch_off) {
      rt::TouchOffFigures& t = st.touch_off.emplace();
      t.configured_height_m = cfg->table.drawing_height_m;
      for (std::size_t i = 0; i < controller.probes_done(); ++i) {
        const rt::ProbeResult& pr = controller.probe_result(i);
        t.points.push_back({pr.x_m, pr.y_m, pr.found, pr.z_m, pr.baseline_m});
      }
      if (touch.all_found) t.height_m = touch.mean_m;
    } else {
      // How far it got: what --resume continues from.
      rt::ProgressFigures& p = st.progress.emplace();
      const ResumePoint& at = recorded;
      p.plan_hash = plan_hash;
      p.config_hash = config_hash;
      p.strokes = plan_strokes;
      p.completed_strokes = at.completed;
      p.finished = at.finished;
      if (at.in_stroke)
        p.in_stroke = rt::ProgressFigures::InStroke{at.completed, at.point, at.x_m, at.y_m};
      p.paused_s = progress.paused_s;
      p.pauses = progress.pauses;
      p.dry_run = options.dry_run;
      p.resumed_from_stroke = stroke_base;
    }
    st.log_dropped = result.log_dropped;
    st.log_rows = writer.written();
    st.log_writer = writer.placement();
    st.deactivated = static_cast<bool>(run.deactivated);
    st.backend.name = std::string((*backend)->name());
    st.backend.pacing = hal::to_string((*backend)->pacing());
    st.backend.fault = run.backend.fault;
    st.backend.counters = run.backend.counters;
    st.config = options.config_path;
    st.plan = options.plan_path;
    if (const Result<> w = write_file_atomically(options.stats_path, st.to_json()); !w) {
      std::fprintf(stderr, "sketchd: %s\n", w.error().c_str());
      return 1;
    }
  }
  if (code != 0) std::fprintf(stderr, "sketchd: stopped: %s\n", controller.describe().c_str());
#ifdef SKETCHBOT_HAVE_VIEW
  if (view) {
    view->finish(code == 0 ? "done" : "stopped: " + controller.describe());
    // The pages polling get the end before the server goes.
    std::this_thread::sleep_for(std::chrono::milliseconds(600));
  }
#endif
  if (options.touch_off && options.write) {
    if (!touch.all_found || exit_with != 0) {
      std::fprintf(stderr, "sketchd: --write: %s not changed: the touch-off did not finish\n",
                   options.config_path.c_str());
      return exit_with != 0 ? exit_with : 1;
    }
    char value[32];
    std::snprintf(value, sizeof value, "%.5f", touch.mean_m);
    auto edited =
        set_yaml_scalar(read_file(options.config_path), "table", "drawing_height_m", value);
    config::Diagnostics check(options.config_path);
    if (!edited || !hal::backends::parse_setup(*edited, check)) {
      std::fprintf(stderr, "sketchd: --write: %s not changed: %s\n", options.config_path.c_str(),
                   edited ? check.format_all().c_str() : edited.error().c_str());
      return 1;
    }
    if (const Result<> w = write_file_atomically(options.config_path, *edited); !w) {
      std::fprintf(stderr, "sketchd: --write: %s\n", w.error().c_str());
      return 1;
    }
    std::printf("sketchd: %s: table.drawing_height_m set to %s\n", options.config_path.c_str(),
                value);
  }
  if (!recorded.finished && !options.touch_off) {
    std::printf("sketchd: %d of %d strokes drawn whole", recorded.completed, plan_strokes);
    if (recorded.in_stroke) std::printf("; stroke %d left on the way", recorded.completed + 1);
    std::printf("%s\n", options.stats_path.empty()
                            ? " (give --stats to be able to --resume)"
                            : ("; continue with --resume " + options.stats_path).c_str());
  }
  if (!run.deactivated) std::fputs(kNotDeactivated, stderr);
  return exit_with;
}

}  // namespace sketchbot::tools
