// The settings of a CAN arm of MIT-protocol actuators, read from its set-up file: each joint's
// ids, transmission and actuator (keys of the joint's entry), and the bus keys of the backend
// block. Shared by the loopback and socketcan backends. Start-up code.
//
//   joints[i]:  can_id (required), can_reply_id, direction (±1), offset_rad, gear_ratio,
//               actuator: {model, variant, position_rad, velocity_rad_s, torque_nm, kp, kd}
//   backend:    silent_cycles, reply_timeout_s, bitrate_bit_s, record_candump
#pragma once

#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/mit/mit_backend.hpp"

namespace sketchbot::hal::mit {

struct MitArmSettings {
  MitBackendOptions mit;
  std::string record_candump;  ///< record the traffic to this candump log ("" = off)
};

/// Reads the MIT keys of a set-up whose backend is `type` (for messages), and checks that the
/// ids are unique, that each actuator's ranges carry its joint's motion, and that the
/// supervisor's feedback timeout and the reply slots fit the bus settings. Errors go to the
/// setup's diagnostics.
MitArmSettings read_mit_settings(config::SetupReader& setup, std::string_view type);

/// Whether `name` can be a Linux network interface (1 to 15 characters, no '/', ':' or
/// spaces); the reader reports it at `v` otherwise.
bool check_ifname(config::Reader& r, const config::Node& v, const std::string& path,
                  const std::string& name);

}  // namespace sketchbot::hal::mit
