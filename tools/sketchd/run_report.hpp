// sketchd's report: what it prints when a run ends, the --stats file, the touch-off's height
// written into the set-up (--write), and how to go on. Start-up code.
#pragma once

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/log_writer.hpp"
#include "sketchbot/rt/session.hpp"
#include "sketchbot/rt/timing.hpp"
#include "sketchd/resume.hpp"
#include "sketchd/run_plan.hpp"
#include "sketchd/sketchd_cli.hpp"

namespace sketchbot::tools {

/// Exit code when deactivate() failed: whatever stopped the run, the arm may still be energised.
inline constexpr int kExitNotDeactivated = 11;

/// The touch-off's heights: each point's said, their mean and spread.
struct TouchOffSummary {
  bool all_found = false;
  double mean_m = 0, min_m = 0, max_m = 0;
};
/// Prints each point's height and their mean and spread (with a warning past 1 mm).
TouchOffSummary summarize_touch_off(const rt::Controller& controller, const rt::ProbeOptions& probe,
                                    const config::RobotConfig& cfg);

/// How a run that ran ended: everything the report reads.
struct RunEnd {
  const SketchdOptions& o;
  const config::RobotConfig& cfg;
  const RunPlan& rp;
  const rt::SessionResult& run;
  const rt::Controller& controller;
  const rt::LoopTiming& timing;
  const rt::LogWriter& writer;
  const hal::Backend& backend;
  rt::StopReason reason;  ///< the controller's, or the cycle limit
  bool log_ok;
  ResumePoint recorded;  ///< in the whole plan's numbers (what --resume reads next)
  rt::Progress progress;
  TouchOffSummary touch;
  /// The process's exit code: a failed deactivation wins, then the stop's reason, then the log.
  [[nodiscard]] int exit_code() const;
};

/// The fault the backend says stopped it, if it names one.
void print_fault(const hal::BackendReport& r);

/// The lines after the loop: why it stopped, the timing, start-up, tracking, the backend's
/// lines, temperature, and the warnings.
void print_run_end(const RunEnd& e);
/// The --stats file (rt::RunStats); 0, or 1 when it cannot be written.
int write_run_stats(const RunEnd& e);
/// --write after a touch-off: the found height into the set-up file, checked before it is
/// replaced. Returns the exit code.
int write_touch_off_height(const RunEnd& e);
/// A run that did not finish: what was drawn and how to go on.
void print_left(const RunEnd& e);

}  // namespace sketchbot::tools
