// Preflight: before anything moves, every point the timed path will visit must pass IK with
// the joint limits, and consecutive cycles must respect the joint speed limits.
#pragma once

#include <string>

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

}  // namespace sketchbot::motion
