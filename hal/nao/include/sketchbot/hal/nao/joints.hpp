// The NAO's 25 joints as LoLA and the DCM name and order them (docs/nao.md).
//
// Every 25-element LoLA array (Position, Stiffness, Temperature, Current, Status) uses this
// order. There is no RHipYawPitch: the hip yaw-pitch joint is one motor, LHipYawPitch.
#pragma once

#include <array>
#include <cstddef>
#include <string_view>

namespace sketchbot::hal::nao {

inline constexpr std::size_t kJointCount = 25;

inline constexpr std::array<std::string_view, kJointCount> kJointNames = {
    "HeadYaw",    "HeadPitch",   "LShoulderPitch", "LShoulderRoll",  "LElbowYaw",
    "LElbowRoll", "LWristYaw",   "LHipYawPitch",   "LHipRoll",       "LHipPitch",
    "LKneePitch", "LAnklePitch", "LAnkleRoll",     "RHipRoll",       "RHipPitch",
    "RKneePitch", "RAnklePitch", "RAnkleRoll",     "RShoulderPitch", "RShoulderRoll",
    "RElbowYaw",  "RElbowRoll",  "RWristYaw",      "LHand",          "RHand"};

/// The index of a joint name in kJointNames, or -1.
constexpr int joint_index(std::string_view name) noexcept {
  for (std::size_t i = 0; i < kJointCount; ++i) {
    if (kJointNames[i] == name) return static_cast<int>(i);
  }
  return -1;
}

/// Temperature status of a joint, as LoLA's `Status` and the DCM's Temperature/Sensor/Status
/// give it: 0 normal, 1 hot (reduction starts), 2 very hot (stiffness reduced by more than
/// 30 %), 3 critical (the robot sets the joint's stiffness to 0).
enum class TemperatureStatus : unsigned char { normal = 0, hot = 1, very_hot = 2, critical = 3 };

}  // namespace sketchbot::hal::nao
