// Set-up shared by the tests of the controller and the loop.
#pragma once

#include <stdexcept>

#include "sketchbot/rt/controller.hpp"
#include "support/setups.hpp"

namespace sketchbot::test {

/// The controller's model of a set-up (which must have one).
inline rt::ControllerModel controller_model(const config::RobotConfig& cfg) {
  auto m = rt::ControllerModel::from(cfg);
  if (!m) throw std::runtime_error(m.error());
  return *m;
}

}  // namespace sketchbot::test
