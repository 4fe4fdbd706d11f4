// The plain types a robot set-up names for the kinematics, and the model's rules on the joint
// list a set-up gives it. No Eigen here: config/ reads these types straight from YAML.
//
// Joint roles go by place in the chain, not by name (names are for people and backends):
//   five joints   shoulder pitch, shoulder roll, elbow yaw (held at 0), elbow roll, wrist yaw
//                 (held): every model kind
//   three joints  shoulder pitch, shoulder roll, elbow roll, the yaws rigid at 0: the reduced
//                 kinds only (a CAN arm of the same structure has just these)
// Start-up code.
#pragma once

#include <array>
#include <cstddef>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <vector>

namespace sketchbot::kinematics {

/// Which chain the drawing IK inverts.
enum class ArmKind {
  /// Exact reduced 3-DOF model (yaw + planar two-link; l1 includes ElbowOffsetY).
  reduced,
  /// The paper's reduced variant (l1 = UpperArmLength, ElbowOffsetY folded into the shoulder):
  /// off by up to 18.5 mm, kept only to reproduce the paper.
  reduced_paper,
  /// The full 5-DOF chain (paper Table 1, corrected).
  full_5dof,
};

/// NAO-structured arm dimensions (metres).
struct NaoArmGeometry {
  double shoulder_offset_y_m = 0;
  double shoulder_offset_z_m = 0;
  double upper_arm_length_m = 0;
  double elbow_offset_y_m = 0;
  double lower_arm_length_m = 0;
  double hand_offset_x_m = 0;
};

struct JointLimits {
  double min_rad = 0;
  double max_rad = 0;
};

enum class CalibrationMethod { four_point, lsq, rigid };

/// What the model needs to know of one configured joint to check its role.
struct ConfiguredJoint {
  std::string_view name;           ///< for messages
  std::optional<double> hold_rad;  ///< given: the joint is held, not driven
};

/// Where each of the five chain joints sits in a configured joint list.
struct JointLayout {
  /// Configured index of each chain joint (RShoulderPitch, RShoulderRoll, RElbowYaw,
  /// RElbowRoll, RWristYaw order); -1: not configured, rigid at 0.
  std::array<int, 5> chain{-1, -1, -1, -1, -1};
  /// Configured index of each driven joint (the IK's three).
  std::array<int, 3> driven{-1, -1, -1};
};

/// A way a joint list breaks the model's rules: which entry (-1: the list as a whole) and why.
struct JointIssue {
  int joint = -1;
  std::string message;
};

/// The model's name for a chain joint's role, e.g. "elbow yaw".
std::string_view chain_role(std::size_t chain_index) noexcept;

/// Every way `joints` breaks the rules of `kind` (the count; which are held; the elbow yaw
/// held at 0). Empty when the list fits. `kind_name` names the kind in messages.
std::vector<JointIssue> check_joint_roles(ArmKind kind, std::string_view kind_name,
                                          std::span<const ConfiguredJoint> joints);

/// The layout of a joint list of `count` entries that passed check_joint_roles.
JointLayout joint_layout(std::size_t count) noexcept;

}  // namespace sketchbot::kinematics
