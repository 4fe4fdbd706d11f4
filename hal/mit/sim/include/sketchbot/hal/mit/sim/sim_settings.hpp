// The simulated actuators' settings in a set-up file: each joint's `sim` block, and the
// loopback backend's injected faults (backend.sim_faults). Start-up code.
//
//   joints[i].sim:      {inertia_kg_m2, viscous_nm_s_rad, coulomb_nm, torque_limit_nm,
//                        gravity_nm, gravity_zero_rad, encoder_counts_per_rev, initial_rad}
//   backend.sim_faults: [{kind, joint, after_frames, delay_s, offset_rad}, ...]
#pragma once

#include <optional>
#include <vector>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

namespace sketchbot::hal::mit::sim {

/// A joint's sim block: the motor + link model at the actuator's output shaft, and the joint
/// angle it starts at.
struct SimBlock {
  ActuatorParams params;
  std::optional<double> initial_rad;  ///< joint angle at start (default hold_rad or 0)
};

/// Each joint's sim block, parallel to the set-up's joints (nullopt where a joint has none).
std::vector<std::optional<SimBlock>> read_sim_blocks(config::SetupReader& setup);

/// backend.sim_faults, by joint index; offset_rad is still a joint angle (the caller maps it to
/// the actuator through the joint's transmission).
std::vector<Fault> read_sim_faults(config::SetupReader& setup);

}  // namespace sketchbot::hal::mit::sim
