// The timed path: a stroke plan turned, once at start-up, into one smooth curve of lines and
// circular arcs in the table frame, time-parameterised on a grid of arc length; sampled each
// cycle without allocation. docs/sketchd.md "Timed path" has the rules and their figures.
//
// Geometry.
//  - Pen down: each stroke's polyline, every corner blended by a tangent arc that stays within
//    motion.corner_tolerance_m of the polyline (its middle is the farthest), its tangent length at
//    most half of either neighbouring segment. A reversal (turn > 179.9°) is a sharp corner: the
//    pen stops there.
//  - Pen up, a hop from one stroke's end A to the next one's start B (both on the paper): one
//    curve with continuous velocity. It leaves A straight up (kTakeoffVerticalM, the fillet
//    after it takes at most half), climbs to the lift height within kTakeoffZoneM of A (measured
//    on the paper), runs level, and lands on B the same way. Outside those two zones it is at
//    least table.pen_up_lift_m above the paper; the fillet over the zone's edge is raised so
//    that it is. A hop shorter than motion.short_hop_m stays low: it rises
//    min(short_hop_height_m, lift) and keeps at least half of that off the vertical legs.
//  - The first stroke is lowered onto from straight above it; the last one is left straight up.
//    The pen is at rest wherever it meets or leaves the paper.
// Timing. Knots every kKnotSpacingM of arc length (at least two intervals per piece). Each
// knot's speed bound is the lowest of: the cruise speed of its pieces (draw or travel), the
// centripetal bound v² ≤ a·r on an arc, and the joint speed bound 0.95·max_speed_rad_s·Δs/|Δq|
// of its intervals (q by IK at the knots); 0 at a sharp corner and at both ends. A backward
// and a forward pass under the tangential acceleration limit give the time-optimal speeds on
// that grid (with first-order constraints and a state-independent acceleration box this is
// what TOPP-RA's reachability computes); each interval then has constant acceleration.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"

namespace sketchbot::motion {

/// Horizontal distance from the take-off and landing points within which a hop may be lower
/// than the lift height.
inline constexpr double kTakeoffZoneM = 0.002;
/// Every hop leaves and meets the paper along this vertical segment (of which the fillet at its
/// top takes at most half).
inline constexpr double kTakeoffVerticalM = 0.001;
/// The grid the time parametrisation runs on.
inline constexpr double kKnotSpacingM = 0.0005;

enum class SegmentKind : std::uint8_t { draw, lift, travel, lower };
const char* to_string(SegmentKind k) noexcept;

/// One piece of the path: a line or a circular arc, and when the pen runs along it.
struct Segment {
  SegmentKind kind = SegmentKind::draw;
  int stroke = 0;  ///< draw: its stroke; lift: the stroke before; travel/lower: the one after
  int point = 0;   ///< draw: the stroke's point the piece starts at (an arc: its corner)
  bool arc = false;
  Eigen::Vector3d from_m = Eigen::Vector3d::Zero(), to_m = Eigen::Vector3d::Zero();  ///< table
  Eigen::Vector3d dir = Eigen::Vector3d::UnitX();  ///< a line's direction; an arc's at its start
  /// An arc: p(d) = center + r·(cos(d/r)·e1 + sin(d/r)·e2), d from 0 to length.
  Eigen::Vector3d center_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d e1 = Eigen::Vector3d::UnitX(), e2 = Eigen::Vector3d::UnitY();
  double radius_m = 0;
  double length_m = 0;
  double s_start_m = 0;  ///< arc length of the whole path at its start
  double v_entry = 0, v_peak = 0, v_exit = 0;
  double t_start_s = 0, t_span_s = 0;
  [[nodiscard]] double duration_s() const noexcept { return t_span_s; }
  [[nodiscard]] double t_end_s() const noexcept { return t_start_s + t_span_s; }
  [[nodiscard]] bool pen_down() const noexcept { return kind == SegmentKind::draw; }
  /// Position and unit tangent d metres into the piece (clamped to it).
  void at(double d, Eigen::Vector3d& p, Eigen::Vector3d& tangent) const noexcept;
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
  /// One grid point of the time parametrisation.
  struct Knot {
    double s_m = 0, v_m_s = 0, t_s = 0;
    double accel = 0;  ///< on the interval to the next knot (constant there)
    int segment = 0;   ///< the piece that interval lies on
  };

  /// Builds the path. Fails with a message for an empty plan, a plan of zero length, or a path
  /// longer than kMaxPathDurationS (IK failures are preflight's to report).
  static Result<TimedPath> build(const Plan& plan, const config::MotionConfig& motion,
                                 const PathGeometry& geometry);

  /// The same in the table frame alone (no arm): the joint speed limits are not applied. The
  /// drawing-time estimate of an offline plan without a robot set-up.
  static Result<TimedPath> build_planar(const Plan& plan, const config::MotionConfig& motion,
                                        double lift_m);

  [[nodiscard]] double duration_s() const noexcept { return duration_s_; }
  [[nodiscard]] const std::vector<Segment>& segments() const noexcept { return segments_; }
  [[nodiscard]] const std::vector<Knot>& knots() const noexcept { return knots_; }
  [[nodiscard]] int stroke_count() const noexcept { return strokes_; }
  /// The path's first point (lifted above the first stroke's start) and its last.
  [[nodiscard]] Eigen::Vector3d start_m() const { return segments_.front().from_m; }
  [[nodiscard]] Eigen::Vector3d end_m() const { return segments_.back().to_m; }
  /// The plan's lengths: its strokes' polylines (the path rounds their corners), and the
  /// straight distances on the paper from each stroke's end to the next one's start.
  [[nodiscard]] double pen_down_length_m() const noexcept { return down_m_; }
  [[nodiscard]] double pen_up_length_m() const noexcept { return up_m_; }

  /// Real-time safe. Amortised O(1) for increasing t (a cursor), O(log n) after a jump back.
  PathSample sample(double t_s) const noexcept;

 private:
  static Result<TimedPath> build_impl(const Plan& plan, const config::MotionConfig& motion,
                                      const PathGeometry* g, double z, double lift_m);
  std::vector<Segment> segments_;
  std::vector<Knot> knots_;
  double duration_s_ = 0;
  double down_m_ = 0, up_m_ = 0;
  int strokes_ = 0;
  mutable std::size_t cursor_ = 0;
};

}  // namespace sketchbot::motion
