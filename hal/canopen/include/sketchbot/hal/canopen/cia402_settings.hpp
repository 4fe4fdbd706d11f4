// The settings of an arm of CiA 402 drives, read from its set-up file (backend protocol
// cia402, on the loopback or socketcan backend). Start-up code.
//
//   joints[i]:  node_id (required, 1..127), direction (±1), gear_ratio, offset_rad,
//               counts_per_rad (default 65536/2π), velocity_units_per_rad_s (default: the
//               counts), following_error_rad (default 0.05)
//   backend:    mode (csp | cst), host_node_id, host_heartbeat_ms, heartbeat_timeout_ms,
//               drive_heartbeat_ms, drive_heartbeat_timeout_ms, following_error_timeout_ms,
//               on_host_loss (quick_stop | disable_voltage | fault: object 0x6007),
//               silent_cycles, reply_timeout_s, sdo_timeout_s, boot_timeout_s, bitrate_bit_s,
//               record_candump
#pragma once

#include <string>
#include <string_view>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/canopen/cia402_backend.hpp"

namespace sketchbot::hal::canopen {

struct Cia402ArmSettings {
  Cia402Options drives;
  std::string record_candump;  ///< "" = off
};

/// Reads the CiA 402 keys of a set-up whose backend is `type` (for messages) and checks that
/// node ids are unique and not the host's, that the heartbeat times make sense together and
/// with the loop, and that the supervisor's feedback timeout comes first. Errors go to the
/// setup's diagnostics.
Cia402ArmSettings read_cia402_settings(config::SetupReader& setup, std::string_view type);

}  // namespace sketchbot::hal::canopen
