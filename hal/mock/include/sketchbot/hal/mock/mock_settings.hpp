// The mock backend's settings, read from a set-up file (backend.mock; docs/config-format.md):
//   command_interface  effort (default) | position
//   pacing             loop (default) | hardware: read() waits for the mock's own tick
//   tick_s, tick_jitter_s, write_delay_s
//   delay_from_cycle, delay_cycles    write() slower from that cycle, for that many (0: on)
//   drop_from_cycle, drop_cycles, drop_every    replies lost
//   read_fault_at_cycle, write_fault_at_cycle, fail_activate, fail_deactivate
// The joints are the set-up's; each starts at hold_rad (else 0) clamped into its limits. The
// keys other backends read in a joint's entry (can_id, actuator, sim, ...) are accepted and
// not used: a set-up switches to the mock by its backend block alone.
// Start-up code.
#pragma once

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"

namespace sketchbot::hal::mock {

/// An ideal mock of a set-up's joints: their names, each starting at hold_rad (else 0) clamped
/// into its limits; the rest at MockOptions' defaults.
MockOptions mock_options(const config::RobotConfig& cfg);

/// The mock backend's options; errors go to the setup's diagnostics.
MockOptions read_mock_settings(config::SetupReader& setup);

}  // namespace sketchbot::hal::mock
