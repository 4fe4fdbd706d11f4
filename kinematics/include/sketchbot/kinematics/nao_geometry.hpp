// Official NAO H25 V4/V5 right-arm geometry (V6 uses the same arm), metres and radians.
// Sources: ros-naoqi nao_description URDF (naoV40/naoV50), Aldebaran H25 links and joints
// pages; see docs/kinematics.md. Torso frame: x forward, y left, z up.
#pragma once

#include <array>
#include <string_view>

namespace sketchbot::kinematics::nao {

inline constexpr double kShoulderOffsetY_m = 0.098;
inline constexpr double kShoulderOffsetZ_m = 0.100;
inline constexpr double kUpperArmLength_m = 0.105;
inline constexpr double kElbowOffsetY_m = 0.015;
inline constexpr double kLowerArmLength_m = 0.05595;
inline constexpr double kHandOffsetX_m = 0.05775;
/// NAOqi's "RArm" point sits HandOffsetZ below the forearm axis: 12.31 mm in the docs,
/// 12.13 mm in the URDF. Our tool point is on the axis unless the config offsets the pen.
inline constexpr double kHandOffsetZDocs_m = 0.01231;
inline constexpr double kHandOffsetZUrdf_m = 0.01213;

struct JointSpec {
  std::string_view name;
  double min_rad;
  double max_rad;
  double max_speed_rad_s;  ///< no-load speed
};

/// Chain order: RShoulderPitch (axis +y), RShoulderRoll (+z), RElbowYaw (+x), RElbowRoll (+z),
/// RWristYaw (+x).
inline constexpr std::array<JointSpec, 5> kRightArmJoints = {{
    {"RShoulderPitch", -2.0857, 2.0857, 8.27},
    {"RShoulderRoll", -1.3265, 0.3142, 7.19},
    {"RElbowYaw", -2.0857, 2.0857, 8.27},
    {"RElbowRoll", 0.0349, 1.5446, 7.19},
    {"RWristYaw", -1.8239, 1.8239, 24.6},
}};

}  // namespace sketchbot::kinematics::nao
