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
#include "common/flags.hpp"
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

namespace {

constexpr const char* kHead =
    "usage: sketchd --config FILE --check\n"
    "       sketchd --config FILE --touch-off [--at X,Y]... [--write] [--log L] [--stats S]\n"
    "       sketchd --config FILE --plan PLAN [--check] [--log LOG.csv] [--stats S.json]\n"
    "               [--clock real|virtual] [--cycles N] [--dry-run] [--resume S.json]\n"
    "\n"
    "The sketchbot controller process: loads the robot set-up and a stroke plan, checks\n"
    "every point of the plan before anything moves (IK, joint limits, joint speeds), then\n"
    "draws it with the hard loop over the configured backend.\n"
    "\n";

constexpr const char* kTail =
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

// --at X,Y: one more touch-off point (up to 8).
FlagSetter touch_point(std::vector<std::array<double, 2>>& points) {
  return [&points](std::string_view v) -> Result<> {
    const std::size_t c = v.find(',');
    std::array<double, 2> xy{};
    if (c == std::string_view::npos || !parse_number(v.substr(0, c), xy[0]) ||
        !parse_number(v.substr(c + 1), xy[1]))
      return fail("X,Y in metres (table frame), e.g. --at 0.06,0.04");
    if (points.size() >= 8) return fail("--at: at most 8 touch-off points");
    points.push_back(xy);
    return ok();
  };
}

// --cycles N: a whole number > 0.
FlagSetter cycle_count(std::uint64_t& target) {
  return [&target](std::string_view v) -> Result<> {
    long long n = 0;
    if (!parse_integer(v, n) || n <= 0) return fail("a whole number > 0");
    target = static_cast<std::uint64_t>(n);
    return ok();
  };
}

// sketchd's flags, declared once: the parser and --help both come from here.
Flags sketchd_flags(SketchdOptions& o) {
  Flags f(kHead, kTail);
  f.add("--config", "FILE", "robot set-up (YAML, docs/config-format.md)", text(o.config_path))
      .add("--plan", "PLAN", "stroke plan (YAML, docs/plan-format.md)", text(o.plan_path))
      .on("--check", "validate only: the config, and with --plan the preflight; exit", o.check_only)
      .add("--log", "LOG.csv", "write the execution log (one line per cycle)", text(o.log_path))
      .add("--stats", "S.json", "write the loop timing statistics as JSON", text(o.stats_path))
      .add("--clock", "C",
           "real (wall-clock periods) or virtual (lock-step with the simulated backend, as fast "
           "as it computes); default: the config's loop.clock",
           choice(o.real_clock, {{"real", true}, {"virtual", false}}, "real or virtual"))
      .add("--cycles", "N", "stop after N cycles (controlled stop)", cycle_count(o.cycles))
      .on("--dry-run",
          "draw the whole plan one pen lift above the paper: reach, timing and clearances on "
          "the robot before ink is spent",
          o.dry_run)
      .add("--resume", "S.json",
           "continue a stopped drawing where the run that wrote these stats left it (the same "
           "plan and set-up files, checked by their hashes)",
           text(o.resume_path))
      .add("--refill-every-m", "L",
           "park the arm for a refill after every L metres of pen-down line, at the end of a "
           "stroke, and wait for the operator as at a pen change",
           number(o.refill_every_m, 0.01, 1000, "metres, 0.01 to 1000"))
      .add("--view", "PORT",
           "serve a live page of the drawing on http://127.0.0.1:PORT/ (0: a free port, "
           "printed): the plan, the pen's path, progress, the state",
           integer(o.view_port, 0, 65535))
      .on("--touch-off",
          "find the paper: lower the pen slowly at each --at point (default: the drawing "
          "region's centre) until it meets the paper, and report the height found against "
          "table.drawing_height_m",
          o.touch_off)
      .add("--at", "X,Y", "a touch-off point, table frame, metres (up to 8)",
           touch_point(o.touch_points_m))
      .on("--write",
          "with --touch-off: set table.drawing_height_m in FILE to the mean height found (the "
          "file's comments are kept)",
          o.write)
      .on("-h, --help", "this text", o.help)
      .on("--version", "print the version", o.version);
  return f;
}

// What the options cannot be together.
Result<> check_combination(const SketchdOptions& o) {
  if (o.touch_off) {
    if (!o.plan_path.empty() || !o.resume_path.empty() || o.dry_run || o.check_only ||
        o.refill_every_m > 0)
      return fail(
          "--touch-off finds the paper: it takes no --plan, --resume, --dry-run, --check or "
          "--refill-every-m");
    return ok();
  }
  if (!o.touch_points_m.empty() || o.write) return fail("--at and --write go with --touch-off");
  if (o.refill_every_m > 0 && o.dry_run)
    return fail("--refill-every-m refills the pen: a --dry-run spends no ink");
  if (!o.check_only && o.plan_path.empty())
    return fail("--plan PLAN is required to draw (or give --check)");
  return ok();
}

}  // namespace

std::string sketchd_usage() {
  SketchdOptions o;
  return sketchd_flags(o).help();
}

Result<SketchdOptions> parse_sketchd_args(std::span<const std::string_view> args) {
  SketchdOptions o;
  const Flags flags = sketchd_flags(o);
  const std::vector<std::string_view> words(args.begin(), args.end());
  const Result<> r = flags.parse(words, o.help, [](std::string_view a) -> Result<> {
    return fail("unknown argument '" + std::string(a) + "' (see --help)");
  });
  if (!r) return Error{r.error()};
  if (o.help || o.version) return o;
  if (o.config_path.empty()) return fail("--config FILE is required");
  if (Result<> c = check_combination(o); !c) return Error{c.error()};
  return o;
}

}  // namespace sketchbot::tools
