// The timed path: a stroke plan turned, once at start-up, into straight segments with
// velocity profiles, in the table frame; sampled each cycle without allocation.
//
// Pen-down strokes run at motion.draw_speed_m_s and draw_accel_m_s2; at each vertex the
// speed is capped by the junction-deviation rule v² = a·δ·s/(1 − s), s = sin(θ/2), θ the
// interior angle (GRBL, saxi), and forward/backward passes make every segment's entry and
// exit speeds reachable; strokes start and end at rest. Between strokes the pen lifts by
// table.pen_up_lift_m, travels lifted, and lowers, each a rest-to-rest move at the travel
// speed and acceleration. Each segment's profile is a trapezoid (or triangle).
// Joint speed limits: a block (a stroke, or the pen-up moves between two) whose sampled joint
// speeds exceed 95 % of a joint's max_speed_rad_s is slowed (speed ·k, acceleration ·k²)
// until they do not.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"

namespace sketchbot::motion {

enum class SegmentKind : std::uint8_t { draw, lift, travel, lower };
const char* to_string(SegmentKind k) noexcept;

struct Segment {
  SegmentKind kind = SegmentKind::draw;
  int stroke = 0;  ///< draw: its stroke; lift: the stroke before; travel/lower: the one after
  int point = 0;   ///< draw: index of the segment's first point in the stroke
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero(), to_m = Eigen::Vector3d::Zero();  ///< table
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();
  double length_m = 0;
  double v_entry = 0, v_peak = 0, v_exit = 0, accel = 0;
  double t_start_s = 0, t_acc_s = 0, t_cruise_s = 0, t_dec_s = 0;
  [[nodiscard]] double duration_s() const noexcept { return t_acc_s + t_cruise_s + t_dec_s; }
  [[nodiscard]] double t_end_s() const noexcept { return t_start_s + duration_s(); }
  [[nodiscard]] bool pen_down() const noexcept { return kind == SegmentKind::draw; }
  /// Distance along the segment (clamped to its length) and speed, tau seconds into it.
  void at(double tau, double& d_m, double& v_m_s) const noexcept;
};

struct PathSample {
  Eigen::Vector3d p_m = Eigen::Vector3d::Zero();    ///< table frame
  Eigen::Vector3d v_m_s = Eigen::Vector3d::Zero();  ///< table frame
  bool pen_down = false;
  int stroke = 0;
  int segment = 0;
  bool done = false;  ///< t at or past the end: the last point, at rest
};

/// The longest path build() accepts (a drawing of a day is a configuration error).
inline constexpr double kMaxPathDurationS = 24 * 3600.0;

class TimedPath {
 public:
  /// Builds the path. Fails with a message for an empty plan, or when slowing a block for the
  /// joint speed limits does not converge (IK failures are preflight's to report).
  static Result<TimedPath> build(const Plan& plan, const config::MotionConfig& motion,
                                 const PathGeometry& geometry);

  /// The same in the table frame alone (no arm): the joint speed limits are not applied. The
  /// drawing-time estimate of an offline plan without a robot set-up.
  static Result<TimedPath> build_planar(const Plan& plan, const config::MotionConfig& motion,
                                        double lift_m);

  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segments_; }
  [[nodiscard]] int stroke_count() const noexcept { return strokes_; }
  /// The path's first point (lifted above the first stroke's start) and its last.
  [[nodiscard]] Eigen::Vector3d start_m() const { return segments_.front().from_m; }
  [[nodiscard]] Eigen::Vector3d end_m() const { return segments_.back().to_m; }
  [[nodiscard]] double pen_down_length_m() const noexcept { return down_m_; }
  [[nodiscard]] double pen_up_length_m() const noexcept { return up_m_; }

  /// Real-time safe. Amortised O(1) for increasing t (a cursor), O(log n) after a jump back.
  PathSample sample(double t_s) const noexcept;

 private:
  static Result<TimedPath> build_impl(const Plan& plan, const config::MotionConfig& motion,
                                      const PathGeometry* g, double z, double lift_m);
  std::vector<Segment> segments_;
  double duration_s_ = 0;
  double down_m_ = 0, up_m_ = 0;
  int strokes_ = 0;
  mutable std::size_t cursor_ = 0;
};

}  // namespace sketchbot::motion
