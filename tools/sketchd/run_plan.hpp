// sketchd's plan job and checks: the plan (or the touch-off's dots) loaded, trimmed for a
// resume, lifted for a dry run and timed; then checked whole before anything moves. Start-up
// code; each step prints its own failure and returns the exit code (0: go on).
#pragma once

#include <optional>
#include <string>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/preflight.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchd/resume.hpp"
#include "sketchd/sketchd_cli.hpp"

namespace sketchbot::tools {

/// What a run draws, and where it stands in the whole plan.
struct RunPlan {
  motion::Plan plan;  ///< what runs (a resume's remainder)
  motion::Plan full;  ///< the whole plan, as a live view shows it
  std::optional<motion::PathGeometry> geometry;
  std::optional<motion::TimedPath> path;
  rt::ProbeOptions probe;  ///< the touch-off's points
  std::string plan_hash, config_hash;
  int strokes = 0;                     ///< the whole plan's strokes
  int stroke_base = 0;                 ///< the whole plan's number of plan's first stroke
  int resumed_point_offset = 0;        ///< the trimmed first stroke's points in the whole's numbers
  std::optional<ResumePoint> resumed;  ///< where the plan was cut, when resuming
  rt::DrawStops stops;  ///< pen changes and refills, in the run's plan's stroke numbers
};

/// The plan job: load (or the touch-off's dots, one lift above the configured paper between),
/// trim for --resume, lift for --dry-run, build the timed path.
int prepare_run_plan(const SketchdOptions& o, const config::RobotConfig& cfg, RunPlan& rp);

/// The checks: sketchd's preflight, the touch-off's reach below the paper, the moves to the
/// rest pose; then the plan's summary line.
int check_run_plan(const SketchdOptions& o, const config::RobotConfig& cfg, const RunPlan& rp);

}  // namespace sketchbot::tools
