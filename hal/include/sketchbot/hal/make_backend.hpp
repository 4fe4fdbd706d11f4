// Builds the backend a robot set-up names (config/), unconfigured: the caller runs the
// lifecycle. Start-up code.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/sim/actuator_sim.hpp"
#include "sketchbot/hal/socketcan/mit_backend.hpp"

namespace sketchbot::hal {

/// The backend of `cfg.backend`, or null with `error` saying why (a backend this build does
/// not have). `clock` paces simulations and stamps logs; it must outlive the backend.
std::unique_ptr<Backend> make_backend(const config::RobotConfig& cfg, const Clock& clock,
                                      std::string& error);

/// The MIT backend's options from a CAN set-up (every joint has its actuator block).
MitBackendOptions mit_options(const config::RobotConfig& cfg);

/// The simulated actuators of a set-up (every joint has its sim block), in actuator
/// coordinates; the initial angle is sim.initial_rad, else hold_rad, else 0 clamped into the
/// joint's limits.
std::vector<sim::SimJoint> sim_joints(const config::RobotConfig& cfg);

}  // namespace sketchbot::hal
