// The socketcan backend's settings, read from a set-up file: the MIT arm (mit_settings.hpp)
// and the CAN interface to bind (backend.interface, required). Start-up code.
#pragma once

#include <string>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/mit/mit_settings.hpp"

namespace sketchbot::hal::socketcan {

struct SocketCanSettings {
  std::string interface;  ///< e.g. can0, vcan0
  mit::MitArmSettings can;
};

/// The socketcan backend's settings; errors go to the setup's diagnostics.
SocketCanSettings read_socketcan_settings(config::SetupReader& setup);

}  // namespace sketchbot::hal::socketcan
