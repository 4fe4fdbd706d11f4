// timed_path.cpp's speed profile (rt/motion/src only): the knots timed under the limits.
#pragma once

#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/motion/timed_path.hpp"

namespace sketchbot::motion::detail {

/// The knots' speeds, times and accelerations: the fastest profile on the grid that stops where
/// `stop` says and keeps the speed and acceleration limits (and, with an arm, 95 % of the
/// joints' speed and acceleration limits). Returns the path's duration; fails for a piece it
/// cannot time or a path over kMaxPathDurationS.
Result<double> time_knots(const std::vector<Segment>& segs, std::vector<TimedPath::Knot>& kn,
                          const std::vector<char>& stop, const config::MotionConfig& motion,
                          const PathGeometry* g);

}  // namespace sketchbot::motion::detail
