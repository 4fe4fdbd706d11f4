// sketch-sim's --fault specs (sketch_sim_faults.cpp): each names its kind, its joint by the
// set-up's name, when it starts and its parameters; bad specs get one line naming the spec.
#pragma once

#include <string>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

namespace sketchbot::tools {

/// --fault for the MIT actuators.
Result<> parse_fault(const std::string& spec, const config::RobotConfig& cfg,
                     hal::mit::sim::Fault& out);
/// --fault for CiA 402 drives.
Result<> parse_drive_fault(const std::string& spec, const config::RobotConfig& cfg,
                           hal::canopen::sim::Fault& out);

}  // namespace sketchbot::tools
