// The simulated drives of a CiA 402 set-up: each joint's `sim` block (the motor + link model,
// read as the MIT side reads it) behind a drive at the joint's node id, and the injected
// faults (backend.sim_faults). Start-up code.
//
//   backend.sim_faults: [{kind, joint, after_frames, code, delay_s}, ...]
//     kind: emcy (code, default 0x4310), blocked, silent, no_sdo_reply, late_boot (delay_s),
//           boot_in_fault
// The drive's own position loop is tuned from the block's inertia J: kp = J·ω², kd = 2·J·ω with
// ω = 60 rad/s (critically damped); its rated torque is the block's torque limit.
#pragma once

#include <optional>
#include <vector>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/canopen/cia402_backend.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"
#include "sketchbot/hal/mit/sim/sim_settings.hpp"

namespace sketchbot::hal::canopen::sim {

constexpr double kServoBandwidth_rad_s = 60;

/// One simulated drive per joint that has a sim block, in joint order; empty unless every
/// joint has one.
std::vector<DriveSpec> drive_specs(const config::RobotConfig& cfg, const Cia402Options& drives,
                                   const std::vector<std::optional<mit::sim::SimBlock>>& blocks);

/// backend.sim_faults of a CiA 402 set-up, by joint index.
std::vector<Fault> read_drive_faults(config::SetupReader& setup);

}  // namespace sketchbot::hal::canopen::sim
