#include "sketchbot/motion/geometry.hpp"

#include "sketchbot/kinematics/nao_geometry.hpp"

namespace sketchbot::motion {

kinematics::ArmKind arm_kind(config::ArmModel m) noexcept {
  switch (m) {
    case config::ArmModel::nao_right_arm_reduced_paper:
      return kinematics::ArmKind::reduced_paper;
    case config::ArmModel::nao_right_arm_5dof:
      return kinematics::ArmKind::full_5dof;
    case config::ArmModel::nao_right_arm_reduced:
      break;
  }
  return kinematics::ArmKind::reduced;
}

kinematics::CalibrationMethod calibration_method(config::CalibrationMethod m) noexcept {
  switch (m) {
    case config::CalibrationMethod::four_point:
      return kinematics::CalibrationMethod::four_point;
    case config::CalibrationMethod::rigid:
      return kinematics::CalibrationMethod::rigid;
    case config::CalibrationMethod::lsq:
      break;
  }
  return kinematics::CalibrationMethod::lsq;
}

Result<kinematics::ArmModel> arm_model(const config::RobotConfig& cfg) {
  namespace nao = kinematics::nao;
  std::array<kinematics::JointLimits, 5> limits{};
  double wrist_hold = 0.0;
  for (std::size_t i = 0; i < 5; ++i) {
    const auto* j = cfg.joint(nao::kRightArmJoints[i].name);
    // A reduced-model arm built without the two yaw joints has them rigid at 0.
    const bool held = i == 2 || i == 4;
    if (j == nullptr && held && cfg.arm.model != config::ArmModel::nao_right_arm_5dof) {
      limits[i] = {0.0, 0.0};
      continue;
    }
    if (j == nullptr) {
      return fail("joint " + std::string(nao::kRightArmJoints[i].name) + " is missing");
    }
    limits[i] = {j->min_rad, j->max_rad};
    if (i == 2 && j->hold_rad.value_or(0.0) != 0.0) {
      return fail("the drawing IK needs RElbowYaw held at 0");
    }
    if (i == 4) wrist_hold = j->hold_rad.value_or(0.0);
  }
  const config::NaoArmGeometry& c = cfg.arm.geometry;
  kinematics::NaoArmGeometry g;
  g.shoulder_offset_y_m = c.shoulder_offset_y_m;
  g.shoulder_offset_z_m = c.shoulder_offset_z_m;
  g.upper_arm_length_m = c.upper_arm_length_m;
  g.elbow_offset_y_m = c.elbow_offset_y_m;
  g.lower_arm_length_m = c.lower_arm_length_m;
  g.hand_offset_x_m = c.hand_offset_x_m;
  return kinematics::ArmModel::make(arm_kind(cfg.arm.model), g, limits, wrist_hold,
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
  return kinematics::fit(calibration_method(c.method), calibration_pairs(c));
}

Result<PathGeometry> path_geometry(const config::RobotConfig& cfg) {
  auto arm = arm_model(cfg);
  if (!arm) return Error{arm.error()};
  const kinematics::CalibrationResult cal = calibration(cfg.calibration);
  if (cal.status != kinematics::CalibrationStatus::ok) return fail("calibration: " + cal.message);
  PathGeometry g{*arm, cal.map, cfg.table.drawing_height_m, cfg.table.pen_up_lift_m, {}};
  for (std::size_t i = 0; i < 3; ++i) {
    const config::JointConfig* j = cfg.joint(config::kDrivenJoints[i]);
    if (j == nullptr) return fail("joint " + std::string(config::kDrivenJoints[i]) + " is missing");
    g.max_speed_rad_s[i] = j->max_speed_rad_s;
  }
  return g;
}

kinematics::IkStatus table_ik(const PathGeometry& g, const Eigen::Vector3d& p_table_m,
                              const kinematics::DrivenJoints& seed,
                              kinematics::DrivenJoints& q) noexcept {
  return kinematics::ik(g.arm, g.table_to_robot.apply(p_table_m), seed, q);
}

}  // namespace sketchbot::motion
