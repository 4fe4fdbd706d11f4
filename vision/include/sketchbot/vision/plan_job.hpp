// The plan job: what sketch-plan does between its command line and its files. A request (the
// picture or SVG, where it goes, how it is prepared, the robot set-up if any) becomes a result:
// the main run (prepared, mapped, planned, timed as sketchd will run it, fitted into the time
// budget, checked by sketchd's preflight), the compare runs and the reports. Host only;
// allocates freely. docs/sketch-plan.md.
//
// The job prints nothing and writes no file: failures come back as one line (naming the
// picture, the set-up or the step), and the program writes the outputs all or none.
#pragma once

#include <array>
#include <functional>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/vision/framing.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/plan_output.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "sketchbot/vision/svg_input.hpp"
#include "sketchbot/vision/tone_check.hpp"

namespace sketchbot::vision {

/// The robot a plan is prepared for: the set-up's sections (its table rectangle, motion limits,
/// loop period) and where its joints start (a simulated joint's initial angle, else its
/// hold_rad; nullopt where the set-up gives neither).
struct PlanRobot {
  std::string name;  ///< the set-up's file, for messages
  config::RobotConfig cfg;
  std::vector<std::optional<double>> start_angles;
};

/// What is asked. Lengths in the units the names say.
struct PlanRequest {
  std::string image;           ///< a picture, or an SVG drawing (by extension or content)
  int size_px = 300;           ///< the picture's longer side is scaled to this (0: as it is)
  double time_budget_s = 600;  ///< tone and portrait are thinned to fit (0: no limit)
  ViewOptions view;            ///< the tone self-check's pen and blur
  std::optional<std::array<double, 2>> region_mm, origin_mm, home_mm;
  bool compare = false;      ///< also the paper's method, the edge mode, the grid hatching
  bool retrace_auto = true;  ///< the retrace limit from the time model
  double flatten_mm = 0.1;   ///< SVG curves: at most this far from the polyline, on the paper
  std::vector<std::string> layers;  ///< SVG: only these layers (empty: every visible one)
  bool actual_size = false;         ///< SVG: at its own size, not fitted
  double hatch_pitch_mm = 1.2;      ///< every hatch layer's pitch (settle_request: its cover)
  FrameOptions frame;               ///< a portrait framed to its faces (framing.hpp)
  PrepareOptions prep;
  std::optional<PlanRobot> robot;
};

/// Derives what follows from the request's values (each hatch layer's cover from the pen and
/// the pitch; the self-check's pen is the hatching's) and checks them with the preparation
/// options: a pitch the pen cannot draw is refused naming both values and the range.
Result<> settle_request(PlanRequest& r);

/// A request's own contradictions, once it is known whether the input is SVG: --compare,
/// --preview are for pictures, --actual-size and --layers for SVG. `preview` says whether a
/// preview picture is wanted.
Result<> check_request(const PlanRequest& r, bool svg, bool preview);

/// SVG by its extension or its first bytes.
bool is_svg_file(const std::string& path);

/// One preparation and what was measured of it.
struct PlanRun {
  Prepared prep;
  motion::Plan plan;
  std::optional<motion::TimedPath> path;  ///< as sketchd will run it (estimate and preflight)
  TimeEstimate time;
  double coverage = 0;
  double retraced_m = 0;          ///< pen-down length drawn a second time
  std::optional<ToneCheck> tone;  ///< a picture's: the tone self-check
  /// A portrait's: whether the drawing reads as its faces (features.hpp).
  std::optional<FaceReadCheck> faces_read;
  std::optional<FaceWitness> faces_witness;  ///< a photo's: the independent detector's view
  double check_ms = 0;
  int points = 0, closed = 0;
  /// The pen's way from home to the first stroke.
  [[nodiscard]] double home_travel_m() const;
};

/// How a tone or portrait plan was fitted into the time budget.
struct BudgetFit {
  double budget_s = 0;        ///< 0: none
  double full_s = 0;          ///< the plan with the whole tone
  bool fitted = false;        ///< something was dropped to fit
  double scale = 1;           ///< the tone's darkness kept
  double salient_min_mm = 0;  ///< salient lines shorter than this dropped (0: none)
  double lines_min_mm = 0;    ///< line modes: strokes shorter than this dropped (0: none)
  /// Portrait: the faces' features kept (less than full where they alone are over the budget)
  FeatureDetail features = FeatureDetail::full;
  int tries = 0;
  double ms = 0;
  std::string dropped;  ///< what was dropped, in words
};

/// The picture (decoded) or the SVG text.
struct PlanInput {
  bool svg = false;
  LoadedImage img;  ///< for SVG: only the page's size in source_width/height
  std::string svg_text;
  double load_ms = 0;
};

/// Where the drawing goes: the robot (if any), its geometry, and the preparation options with
/// the region, the home position and the retrace limit filled in.
struct PlanTarget {
  std::optional<config::RobotConfig> robot;
  std::optional<motion::PathGeometry> geometry;
  PrepareOptions po;
  [[nodiscard]] const config::RobotConfig* cfg() const { return robot ? &*robot : nullptr; }
  [[nodiscard]] const motion::PathGeometry* g() const { return geometry ? &*geometry : nullptr; }
};

/// Everything the job made.
struct PlanResult {
  PlanInput in;
  PlanTarget tg;
  PlanRun main;
  std::optional<PlanRun> paper, edges, grid;  ///< --compare
  std::optional<SvgDrawing> drawing;          ///< SVG input
  BudgetFit fit;
  std::optional<Frame> frame;  ///< a portrait's framing (in the source's pixels)
};

/// The whole job. Fails with one line: a picture that does not load, a region that does not
/// fit the table, nothing to draw, no plan within the budget, a plan that fails the preflight.
Result<PlanResult> run_plan_job(const PlanRequest& r);

/// The plan file: a comment naming the source, mode and order, then the plan's YAML.
std::string plan_file_text(const PlanResult& res);

/// Where the outputs go ("" for the ones not wanted; the plan is always written).
struct PlanOutputs {
  std::string plan, svg, stats, preview;
};

/// Two outputs to the same file are refused.
Result<> check(const PlanOutputs& out);

/// Every output's name and bytes, for writing all or none: the plan, its SVG, the statistics
/// and the preview picture. Fails only when the preview cannot be encoded.
Result<std::vector<std::pair<std::string, std::string>>> plan_output_files(const PlanRequest& r,
                                                                           const PlanResult& res,
                                                                           const PlanOutputs& out);

/// The statistics, for programs (the --stats file; docs/sketch-plan.md names its keys).
std::string plan_report_json(const PlanRequest& r, const PlanResult& res);

/// The statistics, for people: the lines sketch-plan prints (without the "wrote" line).
std::string plan_report_text(const PlanRequest& r, const PlanResult& res);

// The job's steps, for plan_job.cpp and plan_fit.cpp.
namespace plan_job {

/// Prepares with `how`, maps onto the table, times as sketchd will run it, and measures.
using PrepareFn = std::function<Result<Prepared>(const PrepareOptions&)>;
Result<PlanRun> pipeline(const PrepareFn& how, const PrepareOptions& po, const PlanResult& res,
                         const std::string& image_name);

/// Thins the tone (its darkness scale, the faces' as the rest's) until the estimated time fits
/// the budget; with no tone left, drops the shortest salient lines. The fitted run replaces
/// res.main.
/// A portrait framed to its sitters (PlanRequest::frame): the faces the main run found, in the
/// source's pixels, give the crop (framing.hpp); the picture becomes the crop, scaled as asked,
/// and the main run is made again on it with those faces. Nothing for other modes, or when no
/// crop is made (res.frame says why).
Result<> frame_portrait(const PlanRequest& r, const PrepareFn& from_image,
                        const std::string& image_name, PlanResult& res);
/// Line modes (ink, centerline, the paper's, SVG): drops the shortest strokes until the
/// estimated time fits the budget. The fitted run replaces res.main.
Result<> fit_lines_budget(const PlanRequest& r, const PrepareFn& how, const std::string& image_name,
                          PlanResult& res);
Result<> fit_budget(const PlanRequest& r, const PrepareFn& from_image,
                    const std::string& image_name, PlanResult& res);

}  // namespace plan_job

}  // namespace sketchbot::vision
