// The arm both NAO backend suites drive: the five right-arm joints with their official limits
// at stiffness 0.8.
#pragma once

#include "sketchbot/hal/nao/arm.hpp"

namespace sketchbot::test {

inline hal::nao::NaoArmOptions nao_test_arm(double ramp_s) {
  hal::nao::NaoArmOptions a;
  a.joint_names = {"RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"};
  const double lo[] = {-2.0857, -1.3265, -2.0857, 0.0349, -1.8239};
  const double hi[] = {2.0857, 0.3142, 2.0857, 1.5446, 1.8239};
  for (std::size_t i = 0; i < 5; ++i) {
    a.min_rad[i] = lo[i];
    a.max_rad[i] = hi[i];
    a.stiffness[i] = 0.8;
  }
  a.ramp_s = ramp_s;
  a.ramp_down_s = ramp_s;
  return a;
}

}  // namespace sketchbot::test
