// The robot-side geometry a path needs, and where a robot set-up (config/) becomes the plain
// model types of kinematics/: the arm model, the table→robot map, the joint speed limits.
// Start-up code; table_ik is real-time safe.
#pragma once

#include <array>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/kinematics/arm_model.hpp"
#include "sketchbot/kinematics/calibration.hpp"
#include "sketchbot/kinematics/ik.hpp"

namespace sketchbot::motion {

/// The arm model of a set-up, or why it cannot be modelled (a joint list that breaks the
/// model's roles, a pen tip outside the arm's plane, ...).
Result<kinematics::ArmModel> arm_model(const config::RobotConfig& cfg);

/// The point pairs of a calibration block.
std::vector<kinematics::CalibrationPair> calibration_pairs(const config::CalibrationConfig& c);
/// The table→robot map a calibration block stands for: its transform as given, or a fit of
/// its point pairs with its method.
kinematics::CalibrationResult calibration(const config::CalibrationConfig& c);

/// The robot-side geometry a path needs: the arm, the table→robot map, the joint limits.
struct PathGeometry {
  kinematics::ArmModel arm;
  kinematics::AffineMap table_to_robot;
  double drawing_height_m = 0;
  double lift_m = 0;
  std::array<double, 3> max_speed_rad_s{};   ///< driven joints
  std::array<double, 3> max_accel_rad_s2{};  ///< driven joints; 0: not limited
};
/// From a config: the model, the calibration (fitted if given as point pairs), the heights.
Result<PathGeometry> path_geometry(const config::RobotConfig& cfg);

/// Joint angles (driven joints) of a table-frame pen position, or the IK status.
kinematics::IkStatus table_ik(const PathGeometry& g, const Eigen::Vector3d& p_table_m,
                              const kinematics::DrivenJoints& seed,
                              kinematics::DrivenJoints& q) noexcept;

}  // namespace sketchbot::motion
