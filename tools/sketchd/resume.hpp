// Where a stopped drawing got to, and the rest of its plan: what `sketchd --resume STATS`
// continues from. A run's stats record its progress (rt::Progress) and the hashes of the plan
// and set-up files it ran; a resume refuses a stats file whose hashes differ. Start-up code.
#pragma once

#include <cstdint>
#include <string>

#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/run_stats.hpp"

namespace sketchbot::tools {

/// FNV-1a, 64 bits, of a file's bytes, as 16 hex digits ("" when it cannot be read).
std::string file_hash(const std::string& path);
std::string text_hash(std::string_view bytes);

/// Where a drawing got to is the stats' own progress block (rt::ProgressFigures): strokes
/// [0, completed_strokes) drawn whole and, when in_stroke, stroke completed_strokes left on the
/// piece starting at its point in_stroke->point, with the pen at (x_m, y_m).
using ResumePoint = rt::ProgressFigures;

/// Reads the progress of a stats file (sketchd --stats); every error names the file (and the
/// line and column of a bad value). The stats of a dry run are refused: it inked nothing.
Result<ResumePoint> read_resume(const std::string& stats_path);

/// What is left to draw: strokes from `completed` on; when the drawing stopped inside that
/// stroke, it starts at the pen's point projected onto the piece it was on. `dropped_m` is the
/// length of that stroke already drawn. Fails when the point does not fit the plan.
struct Remaining {
  motion::Plan plan;
  int first_stroke = 0;      ///< the original's number of the remaining plan's first stroke
  double seam_offset_m = 0;  ///< how far the pen's point was from the stroke (projection)
  double drawn_m = 0;        ///< the part of the first stroke already drawn
  /// The original's index of the trimmed first stroke's point i is i + point_offset.
  int point_offset = 0;
};
Result<Remaining> remaining_plan(const motion::Plan& plan, const ResumePoint& at);

/// What a run's stats record of how far it got (completed_strokes, finished, in_stroke), in
/// the original plan's numbers; the report fills in the rest of the block. `run` is the
/// controller's, of the plan it drew (`stroke_base` its first stroke); `resumed` the point that
/// plan was cut at (a resumed run), with `point_offset` from remaining_plan(). A resumed run
/// that stopped before its first pen-down sample keeps the seam it was given, so that the
/// next resume neither redraws the part before it nor skips the rest.
ResumePoint recorded_progress(const rt::Progress& run, int stroke_base, int point_offset,
                              const ResumePoint* resumed);

}  // namespace sketchbot::tools
