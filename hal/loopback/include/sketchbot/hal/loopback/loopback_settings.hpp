// The loopback backend's settings, read from a set-up file: the MIT arm (mit_settings.hpp),
// every joint's sim block (sim_settings.hpp), and its own keys of the backend block:
//   bus            "inprocess" (default) or a CAN interface the simulator answers on
//   sim_substep_s  the simulator's integration sub-step
//   sim_faults     faults injected at configure()
// Start-up code.
#pragma once

#include <optional>
#include <vector>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/hal/mit/sim/sim_settings.hpp"

namespace sketchbot::hal::loopback {

/// The loopback backend's options; errors go to the setup's diagnostics.
LoopbackOptions read_loopback_settings(config::SetupReader& setup);

/// The simulated actuators of a CAN arm, in actuator coordinates: each joint's MIT spec with
/// its sim block (joints without one are left out); the initial angle is sim.initial_rad,
/// else hold_rad, else 0 clamped into the joint's limits.
std::vector<mit::sim::SimJoint> sim_joints(
    const config::RobotConfig& cfg, const mit::MitBackendOptions& mit,
    const std::vector<std::optional<mit::sim::SimBlock>>& blocks);

}  // namespace sketchbot::hal::loopback
