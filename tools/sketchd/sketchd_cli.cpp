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

}  // namespace sketchbot::tools
