// Shared set-up of the rt/ and motion tests: the shipped loopback config and plans drawn by
// the tests.
#pragma once

#include <cmath>
#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "support/process.hpp"

namespace sketchbot::test {

/// A shipped set-up (config/NAME), or an exception with its messages.
inline hal::backends::Setup shipped_setup(const std::string& name) {
  config::Diagnostics d(name);
  auto s = hal::backends::load_setup(source("config/" + name), d);
  if (!s) throw std::runtime_error(d.format_all());
  return std::move(*s);
}
inline hal::backends::Setup loopback_setup() {
  return shipped_setup("loopback.yaml");
}
inline config::RobotConfig loopback_config() {
  return loopback_setup().robot;
}
/// The loopback backend's options of a set-up.
inline hal::loopback::LoopbackOptions& loopback_options(hal::backends::Setup& s) {
  return std::get<hal::loopback::LoopbackOptions>(s.backend);
}

/// `n` squares of side `side_m` in a row, plus a diagonal in each: corners and pen lifts.
inline motion::Plan squares(int n = 1, double side_m = 0.04) {
  motion::Plan p;
  p.source_file = "test-plan.yaml";
  for (int i = 0; i < n; ++i) {
    const double x0 = 0.02 + (i % 4) * 0.022, y0 = 0.015 + (i / 4 % 3) * 0.02;
    const double s = std::min(side_m, 0.02);
    const double sx = n == 1 ? side_m : s, sy = n == 1 ? side_m : s * 0.8;
    motion::Stroke sq;
    sq.closed = true;
    sq.points_m = {{x0, y0}, {x0 + sx, y0}, {x0 + sx, y0 + sy}, {x0, y0 + sy}, {x0, y0}};
    sq.mark = {2 + 2 * i, 5};
    motion::Stroke diag;
    diag.points_m = {{x0 + 0.1 * sx, y0 + 0.1 * sy}, {x0 + 0.9 * sx, y0 + 0.9 * sy}};
    diag.mark = {3 + 2 * i, 5};
    p.strokes.push_back(sq);
    p.strokes.push_back(diag);
  }
  return p;
}

}  // namespace sketchbot::test
