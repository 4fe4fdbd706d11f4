// Preflight: before anything moves, every point the timed path will visit must pass IK with
// the joint limits, and consecutive cycles must respect the joint speed limits.
#pragma once

#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"

namespace sketchbot::motion {

struct PreflightReport {
  std::size_t samples = 0;      ///< path samples checked (one per cycle, plus every vertex)
  double peak_speed_ratio = 0;  ///< highest joint speed over its limit, between cycles
  /// Highest joint acceleration (second difference over three cycles) over its limit, for the
  /// joints that have one (max_accel_rad_s2); 0 when none has.
  double peak_accel_ratio = 0;
};

/// The report, or the first failure: stroke, point, where, why (plan file:line:column).
Result<PreflightReport> preflight(const Plan& plan, const TimedPath& path, const PathGeometry& g,
                                  double period_s);

/// The moves to the rest pose (safety.rest_pose; joint space, straight between the angles, as
/// the controller makes them): from the path's end, and from the lift height above every
/// point of every stroke (where a controlled stop starts its move). The pen tip must stay at
/// least half the lift above the paper wherever it is over the table, whose edge towards the
/// robot is `table_edge_y_m` (table frame; beyond it, towards the robot, the arm may go
/// lower). Fails naming the stroke and point, and how low the tip would go.
/// `via` holds the waypoints (driven joints; NaN keeps a joint where it is).
Result<> check_rest_moves(const Plan& plan, const TimedPath& path, const PathGeometry& g,
                          const std::vector<kinematics::DrivenJoints>& via,
                          const kinematics::DrivenJoints& rest, double table_edge_y_m);

}  // namespace sketchbot::motion
