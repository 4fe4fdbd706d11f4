// What stroke preparation writes: the stroke plan (rt's one plan format), its SVG preview, and
// the drawing-time estimate. Host only.
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/kinematics/image_map.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/vision/prepare.hpp"

namespace sketchbot::vision {

/// The prepared strokes as a plan: metres, table frame, the source image and the region.
motion::Plan to_plan(const Prepared& p, const kinematics::TableRegion& region,
                     const std::string& image_name, int width_px, int height_px);

/// An SVG of the plan in millimetres (table x to the right, table y up, so the drawing reads
/// as it will on the paper): the region's outline, a layer "pen-up" with the moves between
/// strokes (dashed, from `home` to the first stroke and between strokes), and a layer
/// "pen-down" with one path per stroke (`id="stroke-N"`, N from 1, as in the plan), and a layer
/// "retraced" over it with the segments drawn a second time (retraced_segments).
std::string plan_svg(const motion::Plan& plan, const kinematics::TableRegion& region,
                     const std::optional<cv::Point2d>& home_m, const std::string& title);

/// The segments drawn a second time: flags[k][i] is 1 when segment i of stroke k (points i to
/// i + 1) repeats, either way round, a segment drawn before it in plan order. Merging retraces
/// by copying a polyline's points, so a retraced segment is an exact copy.
std::vector<std::vector<std::uint8_t>> retraced_segments(const motion::Plan& plan);
/// Their total length.
double retraced_length_m(const motion::Plan& plan);

struct TimeEstimate {
  double total_s = 0;   ///< from lowering onto the first stroke to lifting off the last
  double draw_s = 0;    ///< pen down
  double travel_s = 0;  ///< pen up, between strokes
  double lift_s = 0;    ///< lifting and lowering the pen
  int strokes = 0;
  int pen_lifts = 0;  ///< between strokes: strokes − 1
  double pen_down_m = 0;
  double pen_up_m = 0;  ///< travel between strokes (not from home)
  double mean_draw_speed_m_s = 0;
  bool joint_limits = false;  ///< the path was built with the arm's joint speed limits
};

/// The plan's path as sketchd will run it (motion::TimedPath): draw speed and acceleration with the
/// junction-deviation corner rule, rest-to-rest pen-up moves at the travel limits over the lift
/// height, and — with `geometry` — every block slowed until the joint speeds stay under their
/// limits, exactly as sketchd builds it; without, the table frame alone over `lift_m`.
Result<motion::TimedPath> plan_path(const motion::Plan& plan, const config::MotionConfig& limits,
                                    const motion::PathGeometry* geometry, double lift_m);

/// The time and lengths of that path, split by what the pen does.
TimeEstimate estimate_time(const motion::TimedPath& path, bool joint_limits);

/// The longest retrace retrace_break_even_m considers.
inline constexpr double kMaxRetraceM = 0.1;

/// What a pen lift costs, as pen-down length, under the same time model (plan_path): the
/// longest spur L (in 0.5 mm steps, up to kMaxRetraceM) for which drawing it out and back in
/// one stroke takes no longer than drawing it out, lifting the pen at its end and landing at
/// its foot again. Measured on a 20 mm stroke at `at` (the region's centre) with the spur at
/// right angles from its middle. The hop is not linear in L (hops under motion.short_hop_m
/// stay low), so this is a scan, not a fit; 0 when retracing never pays.
Result<double> retrace_break_even_m(const config::MotionConfig& limits,
                                    const motion::PathGeometry* geometry, double lift_m,
                                    const cv::Point2d& at);

}  // namespace sketchbot::vision
