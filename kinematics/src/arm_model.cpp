#include "sketchbot/kinematics/arm_model.hpp"

#include <cmath>
#include <numbers>

#include "sketchbot/kinematics/nao_geometry.hpp"

namespace sketchbot::kinematics {
namespace {

constexpr double kHalfPi = std::numbers::pi / 2;
// A pen tip closer than this to the arm's plane counts as in it.
constexpr double kPlaneTolerance_m = 1e-9;

Eigen::Isometry3d base_frame(double y_m, double z_m) {
  Eigen::Isometry3d b = Eigen::Isometry3d::Identity();
  b.translate(Vec3(0, y_m, z_m));
  b.rotate(Eigen::AngleAxisd(kHalfPi, Vec3::UnitX()));
  return b;
}

}  // namespace

Result<ArmModel> ArmModel::make(ArmKind kind, const NaoArmGeometry& g,
                                const std::array<JointLimits, 5>& limits, double wrist_yaw_hold_rad,
                                const std::array<double, 3>& pen_offset_m) {
  ArmModel m;
  m.kind = kind;
  m.geometry = g;
  m.limits = limits;
  m.elbow_yaw_hold_rad = 0.0;
  m.wrist_yaw_hold_rad = wrist_yaw_hold_rad;
  m.pen_offset_m = pen_offset_m;
  const auto [px, py, pz] = pen_offset_m;

  // Full chain (paper Table 1 with its errors corrected).
  m.full.base = base_frame(-g.shoulder_offset_y_m, g.shoulder_offset_z_m);
  m.full.rows = {{
      {0.0, 0.0, 0.0, 0.0, -1.0},
      {-kHalfPi, 0.0, 0.0, -kHalfPi, 1.0},
      {-kHalfPi, g.elbow_offset_y_m, g.upper_arm_length_m, 0.0, 1.0},
      {kHalfPi, 0.0, 0.0, 0.0, 1.0},
      {-kHalfPi, 0.0, g.lower_arm_length_m, 0.0, 1.0},
  }};
  m.full.tool_m = Vec3(-py, -pz, g.hand_offset_x_m + px);

  // Reduced chain: the pen tip seen from the elbow, in the forearm frame (after the held
  // RWristYaw). Its component along the elbow-roll axis leaves the plane the IK works in.
  const double c5 = std::cos(wrist_yaw_hold_rad), s5 = std::sin(wrist_yaw_hold_rad);
  const double xf = g.lower_arm_length_m + g.hand_offset_x_m + px;
  const double yf = c5 * py - s5 * pz;
  const double zf = s5 * py + c5 * pz;
  if (std::abs(zf) > kPlaneTolerance_m) {
    return fail("the pen tip is " + std::to_string(zf * 1e3) +
                " mm off the arm's plane (along the elbow-roll axis, with RWristYaw held at " +
                std::to_string(wrist_yaw_hold_rad) +
                " rad); the drawing IK needs it in the plane: change tool.pen_offset_m or the "
                "held RWristYaw");
  }
  m.l2_m = std::hypot(xf, yf);
  m.gamma_rad = std::atan2(yf, xf);
  if (kind == ArmKind::reduced_paper) {
    // The paper folds ElbowOffsetY into the shoulder: exact only at RShoulderRoll = 0.
    m.l1_m = g.upper_arm_length_m;
    m.delta_rad = 0.0;
    m.shoulder_m = Vec3(0, -(g.shoulder_offset_y_m + g.elbow_offset_y_m), g.shoulder_offset_z_m);
  } else {
    m.l1_m = std::hypot(g.upper_arm_length_m, g.elbow_offset_y_m);
    m.delta_rad = std::atan2(-g.elbow_offset_y_m, g.upper_arm_length_m);
    m.shoulder_m = Vec3(0, -g.shoulder_offset_y_m, g.shoulder_offset_z_m);
  }
  m.reduced.base = base_frame(m.shoulder_m.y(), m.shoulder_m.z());
  m.reduced.rows = {{
      {0.0, 0.0, 0.0, 0.0, -1.0},
      {-kHalfPi, 0.0, 0.0, m.delta_rad, 1.0},
      {0.0, m.l1_m, 0.0, -m.delta_rad + m.gamma_rad, 1.0},
  }};
  m.reduced.tool_m = Vec3(m.l2_m, 0, 0);

  for (std::size_t i = 0; i < 5; ++i) {
    // Held joints may be rigid (min = max = the held angle); driven ones need a range.
    const bool held = i == 2 || i == 4;
    if (held ? !(limits[i].min_rad <= limits[i].max_rad)
             : !(limits[i].min_rad < limits[i].max_rad)) {
      return fail("joint " + std::string(nao::kRightArmJoints[i].name) + ": empty limits");
    }
  }
  if (wrist_yaw_hold_rad < limits[4].min_rad || wrist_yaw_hold_rad > limits[4].max_rad ||
      0.0 < limits[2].min_rad || 0.0 > limits[2].max_rad) {
    return fail("a held joint angle lies outside its limits");
  }
  return m;
}

ArmModel ArmModel::nao_default(ArmKind kind) {
  NaoArmGeometry g;
  g.shoulder_offset_y_m = nao::kShoulderOffsetY_m;
  g.shoulder_offset_z_m = nao::kShoulderOffsetZ_m;
  g.upper_arm_length_m = nao::kUpperArmLength_m;
  g.elbow_offset_y_m = nao::kElbowOffsetY_m;
  g.lower_arm_length_m = nao::kLowerArmLength_m;
  g.hand_offset_x_m = nao::kHandOffsetX_m;
  std::array<JointLimits, 5> limits{};
  for (std::size_t i = 0; i < 5; ++i) {
    limits[i] = {nao::kRightArmJoints[i].min_rad, nao::kRightArmJoints[i].max_rad};
  }
  return *make(kind, g, limits, 0.0, {0, 0, 0});
}

NaoJoints ArmModel::expand(const DrivenJoints& q) const noexcept {
  NaoJoints all;
  all << q[0], q[1], elbow_yaw_hold_rad, q[2], wrist_yaw_hold_rad;
  return all;
}

}  // namespace sketchbot::kinematics
