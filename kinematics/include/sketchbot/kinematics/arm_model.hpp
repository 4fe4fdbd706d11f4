// The NAO right-arm models: an immutable description built once at start-up from plain
// geometry and limits (the motion library converts a robot set-up into them).
//
// Joint vectors:
//   NaoJoints    (5) RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, RWristYaw
//   DrivenJoints (3) RShoulderPitch, RShoulderRoll, RElbowRoll — what the IK solves for
// Positions are metres in the NAO torso frame (x forward, y left, z up).
//
// Two chains, both modified DH (docs/kinematics.md, paper Tables 1 and 2 corrected):
//   full    5 rows: base Trans(0,-SY,SZ)·Rx(+90°); rows (alpha, a, d, theta):
//             1 (0, 0, 0, -q1)  2 (-90°, 0, 0, q2 - 90°)  3 (-90°, ElbowOffsetY, UpperArm, q3)
//             4 (+90°, 0, 0, q4)  5 (-90°, 0, LowerArm, q5); tool (-py, -pz, HandX + px) in frame 5
//   reduced 3 rows (yaw + planar two-link): rows 1 (0,0,0,-q1)  2 (-90°,0,0,q2+δ)  3
//   (0,l1,0,q4-δ+γ);
//             tool (l2, 0, 0); l1 = |(UpperArm, ElbowOffsetY)|, δ = atan2(-ElbowOffsetY, UpperArm),
//             l2 and γ from the forearm and the in-plane part of the pen offset.
//   The paper's legacy reduced variant: l1 = UpperArm, δ = 0, shoulder at y = -(SY + ElbowOffsetY).
#pragma once

#include <Eigen/Core>
#include <array>
#include <optional>
#include <string>

#include "sketchbot/core/result.hpp"
#include "sketchbot/kinematics/dh.hpp"
#include "sketchbot/kinematics/model_types.hpp"

namespace sketchbot::kinematics {

using Vec3 = Eigen::Vector3d;
using NaoJoints = Eigen::Matrix<double, 5, 1>;
using DrivenJoints = Eigen::Matrix<double, 3, 1>;

enum class Joint : int { shoulder_pitch = 0, shoulder_roll, elbow_yaw, elbow_roll, wrist_yaw };
/// Index in NaoJoints of each DrivenJoints entry.
inline constexpr std::array<int, 3> kDrivenIndex = {0, 1, 3};

struct ArmModel {
  ArmKind kind = ArmKind::reduced;
  NaoArmGeometry geometry;
  std::array<double, 3> pen_offset_m{0, 0, 0};  ///< wrist frame, from the hand point
  std::array<JointLimits, 5> limits{};
  double elbow_yaw_hold_rad = 0;  ///< always 0 for the reduced models
  double wrist_yaw_hold_rad = 0;

  DhChain<5> full;     ///< the 5-DOF chain
  DhChain<3> reduced;  ///< the chain the IK inverts (exact, or the paper's legacy variant)

  // Derived parameters of the reduced chain (kept for the closed-form IK).
  double l1_m = 0, l2_m = 0;
  double delta_rad = 0;  ///< RShoulderRoll = t2 - δ, RElbowRoll = t3 + δ - γ
  double gamma_rad = 0;  ///< direction of the pen tip from the forearm axis, in the arm plane
  Vec3 shoulder_m = Vec3::Zero();  ///< origin of the reduced chain's base frame, torso frame

  /// The official NAO geometry and limits, tool on the forearm axis, both yaws held at 0.
  static ArmModel nao_default(ArmKind kind = ArmKind::reduced);
  /// The model of every parameter given, or why it cannot be modelled (a pen tip outside the
  /// arm's plane, empty limits, a held angle outside its limits).
  static Result<ArmModel> make(ArmKind kind, const NaoArmGeometry& g,
                               const std::array<JointLimits, 5>& limits, double wrist_yaw_hold_rad,
                               const std::array<double, 3>& pen_offset_m);

  /// Full joint vector from the driven joints (held joints at their configured angles).
  [[nodiscard]] NaoJoints expand(const DrivenJoints& q) const noexcept;
};

}  // namespace sketchbot::kinematics
