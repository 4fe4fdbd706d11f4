// The NAO right arm's weight: its links' published masses and centres of mass (NAO H25 V5 URDF,
// ros-naoqi/nao_robot nao_description/urdf/naoV50_generated_urdf/nao_arms.xacro) and the
// gravity torque on each of its five joints at a pose, with a pen at the tool point. The
// simulated body (sim/plant.hpp) moves under it; the backends' gravity feedforward
// (NaoArmOptions::gravity) biases the position targets by it. Real-time safe.
#pragma once

#include <array>
#include <cstddef>

namespace sketchbot::hal::nao {

inline constexpr std::size_t kArmChain = 5;  ///< RShoulderPitch … RWristYaw

struct ArmLink {
  double mass_kg;
  std::array<double, 3> com_m;  ///< in the frame after its joint
};

/// RShoulder, RBicep, RElbow, RForeArm, r_wrist (with the hand): link k moves with joints 0..k.
inline constexpr std::array<ArmLink, kArmChain> kRightArmLinks = {{
    {0.09304, {-0.00165, 0.02663, 0.00014}},
    {0.15777, {0.02455, -0.00563, 0.0033}},
    {0.06483, {-0.02744, 0.0, -0.00014}},
    {0.07761, {0.02556, -0.00281, 0.00076}},
    {0.18533, {0.03434, 0.00088, 0.00308}},
}};

/// The torque gravity puts on each joint (N·m about its axis; + turns the joint positive) at
/// `q` (chain order), with `pen_kg` at `tool_m` (wrist frame) and g = 9.81 m/s² down the torso z.
std::array<double, kArmChain> right_arm_gravity_nm(const std::array<double, kArmChain>& q,
                                                   double pen_kg,
                                                   const std::array<double, 3>& tool_m) noexcept;

}  // namespace sketchbot::hal::nao
