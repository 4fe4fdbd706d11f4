// The controller process `sketchd`: its command line, and the run that prints and reports
// around rt::run_session (start-up code; may allocate). A library, so its tests link it.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::tools {

struct SketchdOptions {
  std::string config_path;
  std::string plan_path;
  std::string log_path;
  std::string stats_path;
  std::optional<bool> real_clock;  ///< --clock real|virtual overrides loop.clock
  std::uint64_t cycles = 0;        ///< --cycles N: stop after N cycles (0: run to the end)
  bool check_only = false;
  bool dry_run = false;     ///< --dry-run: the whole plan one lift above the paper
  std::string resume_path;  ///< --resume STATS: continue where that run stopped
  bool touch_off = false;   ///< --touch-off: find the paper instead of drawing
  std::vector<std::array<double, 2>> touch_points_m;  ///< --at X,Y (table frame, metres)
  bool write = false;         ///< --write: the found height into the config file
  int view_port = -1;         ///< --view PORT: the live page on 127.0.0.1 (0: any free port)
  double refill_every_m = 0;  ///< --refill-every-m L: park for a refill after L m of line
  bool help = false;
  bool version = false;
};

/// Parses the arguments after the program name (`--opt value` and `--opt=value`): the options,
/// or a one-line reason.
Result<SketchdOptions> parse_sketchd_args(std::span<const std::string_view> args);

/// The --help text (from the flags' declaration).
std::string sketchd_usage();

/// Runs sketchd with parsed options, printing to stdout/stderr. Returns the process exit
/// code (sketchd_usage() lists them).
int run_sketchd(const SketchdOptions& options);

/// Toggles the pause of a running run_sketchd(), as SIGUSR1 does. Async-signal-safe.
void toggle_pause() noexcept;

/// Asks a running run_sketchd() for a controlled stop, as SIGINT/SIGTERM do (the NAOqi
/// module's stop(), which has no signal to send). Async-signal-safe.
void request_stop() noexcept;

}  // namespace sketchbot::tools
