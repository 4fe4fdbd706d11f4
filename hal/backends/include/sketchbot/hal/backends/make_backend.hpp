// The config-aware factory: builds the backend a robot set-up names (config/), unconfigured;
// the caller runs the lifecycle. The one place of the HAL that knows the config. Start-up code.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/mit_backend.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/hal/nao/arm.hpp"
#include "sketchbot/hal/nao/lola_backend.hpp"
#include "sketchbot/hal/sim/actuator_sim.hpp"

namespace sketchbot::hal {

/// The backend of `cfg.backend`, or why not (a backend this build does not have). `clock` is
/// the loop's (virtual for lock-step runs): backends keep their time on it, simulations step
/// to it, logs are stamped with it. It must outlive the backend.
Result<std::unique_ptr<Backend>> make_backend(const config::RobotConfig& cfg, Clock& clock);

/// The MIT backend's options from a CAN set-up (every joint has its actuator block).
MitBackendOptions mit_options(const config::RobotConfig& cfg);

/// The simulated actuators of a set-up (every joint has its sim block), in actuator
/// coordinates; the initial angle is sim.initial_rad, else hold_rad, else 0 clamped into the
/// joint's limits.
std::vector<sim::SimJoint> sim_joints(const config::RobotConfig& cfg);
/// The loopback simulator's faults from backend.sim_faults (joint offsets at the actuator).
std::vector<sim::Fault> sim_faults(const config::RobotConfig& cfg);

/// The mock backend's options from a set-up: its mock block, the joints' names, and initial
/// positions at hold_rad (else 0) clamped into each joint's limits.
MockOptions mock_options(const config::RobotConfig& cfg);

/// The NAO arm mapping of a set-up: its joints (NAO names), limits and stiffness, the ramp,
/// and the other joints' stiffness (backend.other_joints). Fails on an other joint that is
/// also driven.
Result<nao::NaoArmOptions> nao_arm_options(const config::RobotConfig& cfg);

/// The LoLA backend's options from a set-up (backend type nao, interface lola).
Result<nao::LolaOptions> lola_options(const config::RobotConfig& cfg);

}  // namespace sketchbot::hal
