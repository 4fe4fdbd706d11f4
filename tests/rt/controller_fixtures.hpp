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

/// A touch-off at two points: the plan of their dots (the path between them) and the probe.
struct TwoPointTouchOff {
  motion::Plan dots;
  rt::ProbeOptions probe;
  TwoPointTouchOff() {
    motion::Stroke a, b;
    a.points_m = {{0.03, 0.03}};
    b.points_m = {{0.08, 0.05}};
    dots.strokes = {a, b};
    probe.count = 2;
    probe.xy_m[0] = {0.03, 0.03};
    probe.xy_m[1] = {0.08, 0.05};
  }
};

}  // namespace sketchbot::test
