// What a drawing run did: sketchd's execution log read back against its plan — the executed
// strokes, the end-effector error in the table frame (per axis, as the paper's Table 3 reports
// it), the time spent per phase — and the overlay picture of planned against executed strokes.
// Host only.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/motion/plan.hpp"

namespace sketchbot::vision {

/// Per-axis statistics of the error measured − reference (x, y, z, table frame, metres).
struct AxisErrors {
  std::uint64_t samples = 0;
  std::array<double, 3> mean{}, mse{}, variance{}, max_abs{};
  double rms_xy = 0, max_xy = 0;  ///< of the in-plane error's length
};

/// How the reference moved (docs/sketchd.md "Timed path"): the figures of the motion rules.
struct MotionFigures {
  /// Pen-up stretches of the reference between two pen-down ones, and their time in total.
  int hops = 0;
  double hops_s = 0;
  double pen_down_s = 0;  ///< draw-phase rows with the pen down, one cycle each
  /// The reference's largest distance from its planned stroke while the pen is down (in the
  /// table plane): the corner blending's tolerance, as executed.
  double reference_off_plan_max_m = 0;
  /// The reference's lowest height above the paper during a hop, farther than
  /// motion::kTakeoffZoneM (on the paper) from the hop's take-off and landing points: over every
  /// hop, and over those whose ends are at least the default motion.short_hop_m apart (shorter
  /// ones stay low by design). NaN when none.
  double lowest_up_m = 0, lowest_up_full_m = 0;
};

struct RunReport {
  std::string log_file;
  MotionFigures motion;
  std::size_t rows = 0;
  double period_s = 0;           ///< the log's cycle (median row spacing)
  double controller_time_s = 0;  ///< first to last row, plus one cycle
  double approach_s = 0, draw_s = 0, return_s = 0, stop_s = 0;
  /// Paused (the pause's lift, hold and landing) and parked for a pen change or a refill
  /// (waiting for the operator included): apart from the stop's time.
  double paused_s = 0, change_s = 0;
  std::string final_phase;                ///< the last row's phase ("finished" after any stop)
  bool has_cycles = false;                ///< the log has the cycle column (gaps can be seen)
  std::uint64_t log_gaps = 0;             ///< places where cycle numbers jump
  std::uint64_t log_missing_cycles = 0;   ///< rows missing in them (and before the first)
  int strokes_started = 0;                ///< distinct strokes with a pen-down sample
  std::vector<std::uint8_t> stroke_seen;  ///< per planned stroke: it has a pen-down sample
  double executed_down_m = 0;             ///< measured path length, pen down (resampled every 1 mm)
  double executed_up_m = 0;  ///< measured path length in the table plane, pen up, draw phase
  AxisErrors error;          ///< pen-down samples of the draw phase
  /// Distance of each measured pen-down point from its planned stroke (in the table plane).
  double deviation_rms_m = 0, deviation_max_m = 0;
  /// The executed pen-down path, one polyline per stretch of pen-down rows (x, y).
  std::vector<std::vector<std::array<double, 2>>> executed;
  std::vector<int> executed_stroke;  ///< the plan's stroke of each (its pen's colour)
  /// The executed pen-up path in the draw phase, likewise.
  std::vector<std::vector<std::array<double, 2>>> executed_up;
};

/// Reads a sketchd log (docs/sketchd.md: the columns by name) against its plan. Every error names
/// `log:line:column`; a log whose strokes the plan does not have, or whose pen-down reference
/// leaves the planned stroke by more than 1 mm, is refused as another plan's.
std::optional<RunReport> read_run_log(const std::string& path, const motion::Plan& plan,
                                      config::Diagnostics& diag);
/// The same from the log's text (`path` is what the report calls it).
std::optional<RunReport> parse_run_log(std::string_view text, const std::string& path,
                                       const motion::Plan& plan, config::Diagnostics& diag);

/// One report of several logs of the same plan, in order: a drawing stopped and resumed
/// (sketchd --resume). Times, rows and lengths add up, the executed paths are joined, the
/// errors are pooled over all samples, the strokes started are their union.
RunReport merge_run_reports(const std::vector<RunReport>& runs);

/// The overlay in millimetres: the region, the planned strokes (wide, light), the executed
/// pen-down path (thin, dark) and the executed pen-up path (dashed), one layer each.
std::string overlay_svg(const motion::Plan& plan, const RunReport& run, const std::string& title);

/// The same as a PNG (OpenCV, `px_per_mm` pixels per millimetre, with a legend). Empty on
/// failure to encode.
std::string overlay_png(const motion::Plan& plan, const RunReport& run, double px_per_mm = 8);

/// The drawing region of a plan: its region_m, else its bounding box with a 5 mm margin.
std::array<double, 4> plan_region(const motion::Plan& plan);

}  // namespace sketchbot::vision
