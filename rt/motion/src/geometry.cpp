#include "sketchbot/motion/geometry.hpp"

namespace sketchbot::motion {

Result<kinematics::ArmModel> arm_model(const config::RobotConfig& cfg) {
  std::vector<kinematics::ConfiguredJoint> joints;
  for (const config::JointConfig& j : cfg.joints) joints.push_back({j.name, j.hold_rad});
  const auto issues =
      kinematics::check_joint_roles(cfg.arm.model, config::to_string(cfg.arm.model), joints);
  if (!issues.empty()) return fail(issues.front().message);
  const kinematics::JointLayout layout = cfg.layout();
  std::array<kinematics::JointLimits, 5> limits{};
  double wrist_hold = 0.0;
  for (std::size_t i = 0; i < 5; ++i) {
    // A reduced-model arm built without the two yaw joints has them rigid at 0.
    if (layout.chain[i] < 0) continue;
    const config::JointConfig& j = cfg.joints[static_cast<std::size_t>(layout.chain[i])];
    limits[i] = {j.min_rad, j.max_rad};
    if (i == 4) wrist_hold = j.hold_rad.value_or(0.0);
  }
  return kinematics::ArmModel::make(cfg.arm.model, cfg.arm.geometry, limits, wrist_hold,
                                    cfg.tool.pen_offset_m);
}

std::vector<kinematics::CalibrationPair> calibration_pairs(const config::CalibrationConfig& c) {
  std::vector<kinematics::CalibrationPair> out;
  for (const auto& p : c.point_pairs) {
    out.push_back({Eigen::Vector3d(p.table_m[0], p.table_m[1], p.table_m[2]),
                   Eigen::Vector3d(p.robot_m[0], p.robot_m[1], p.robot_m[2])});
  }
  return out;
}

kinematics::CalibrationResult calibration(const config::CalibrationConfig& c) {
  if (c.table_to_robot) {
    kinematics::CalibrationResult r;
    r.map = kinematics::AffineMap::from_rows(*c.table_to_robot);
    return r;
  }
  return kinematics::fit(c.method, calibration_pairs(c));
}

Result<PathGeometry> path_geometry(const config::RobotConfig& cfg) {
  auto arm = arm_model(cfg);
  if (!arm) return Error{arm.error()};
  const kinematics::CalibrationResult cal = calibration(cfg.calibration);
  if (cal.status != kinematics::CalibrationStatus::ok) return fail("calibration: " + cal.message);
  PathGeometry g{*arm, cal.map, cfg.table.drawing_height_m, cfg.table.pen_up_lift_m, {}, {}};
  const kinematics::JointLayout layout = cfg.layout();
  for (std::size_t i = 0; i < 3; ++i) {
    const config::JointConfig& j = cfg.joints[static_cast<std::size_t>(layout.driven[i])];
    g.max_speed_rad_s[i] = j.max_speed_rad_s;
    g.max_accel_rad_s2[i] = j.max_accel_rad_s2;
  }
  return g;
}

kinematics::IkStatus table_ik(const PathGeometry& g, const Eigen::Vector3d& p_table_m,
                              const kinematics::DrivenJoints& seed,
                              kinematics::DrivenJoints& q) noexcept {
  return kinematics::ik(g.arm, g.table_to_robot.apply(p_table_m), seed, q);
}

}  // namespace sketchbot::motion
