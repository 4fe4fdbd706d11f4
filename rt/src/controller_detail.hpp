// What the controller's source files share (rt/src only): the names they use and the cosine
// profile every move of the controller follows.
#pragma once

#include <array>
#include <cmath>
#include <numbers>

#include "sketchbot/rt/controller.hpp"

namespace sketchbot::rt {

using Eigen::Vector3d;
using kinematics::DrivenJoints;
using kinematics::IkStatus;
using motion::table_ik;
using Joints = std::array<double, hal::kMaxJoints>;

// 0 → 1 as x goes 0 → 1, at rest at both ends.
inline double cosine_step(double x) noexcept {
  return 0.5 - 0.5 * std::cos(std::numbers::pi * x);
}

}  // namespace sketchbot::rt
