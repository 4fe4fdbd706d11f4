// The CiA 402 drive state machine as the host sees it: the state a statusword (0x6041) shows,
// and the controlword (0x6040) that takes a drive one step towards where the host wants it.
// Real-time safe (pure functions).
//
//   statusword bits: 0 ready to switch on, 1 switched on, 2 operation enabled, 3 fault,
//   4 voltage enabled, 5 quick stop (0 = quick stop active), 6 switch on disabled, 7 warning,
//   9 remote, 10 target reached, 11 internal limit active, 12 (CSP) drive follows the command,
//   13 (CSP) following error.
//   controlword: Shutdown 0x06, Switch on 0x07, Enable operation 0x0F, Disable voltage 0x00,
//   Quick stop 0x02, Disable operation 0x07, Fault reset = a rising edge of bit 7.
#pragma once

#include <cstdint>

namespace sketchbot::hal::canopen {

enum class DriveState : std::uint8_t {
  not_ready_to_switch_on,
  switch_on_disabled,
  ready_to_switch_on,
  switched_on,
  operation_enabled,
  quick_stop_active,
  fault_reaction_active,
  fault,
};
const char* to_string(DriveState s) noexcept;

/// The state a statusword shows (CiA 402 masks 0x4F / 0x6F).
DriveState decode_statusword(std::uint16_t statusword) noexcept;
/// The statusword bits 0..6 a drive in state `s` shows (voltage enabled in the powered states).
std::uint16_t statusword_of(DriveState s) noexcept;

namespace controlword {
constexpr std::uint16_t disable_voltage = 0x0000;
constexpr std::uint16_t quick_stop = 0x0002;
constexpr std::uint16_t shutdown = 0x0006;
constexpr std::uint16_t switch_on = 0x0007;  ///< also Disable operation
constexpr std::uint16_t enable_operation = 0x000F;
constexpr std::uint16_t fault_reset = 0x0080;  ///< acts on the rising edge of bit 7
}  // namespace controlword

/// Where the host is taking a drive.
enum class DriveGoal : std::uint8_t {
  operation_enabled,   ///< activate(): Shutdown → Switch on → Enable operation
  switch_on_disabled,  ///< deactivate(): Disable operation → Shutdown → Disable voltage
};

/// The controlword to send next, given the drive's state and the controlword sent last (so a
/// fault reset is always a rising edge: 0x80 follows something without bit 7).
std::uint16_t next_controlword(DriveState s, DriveGoal goal, std::uint16_t last_sent) noexcept;

/// True when the drive is where the goal wants it.
constexpr bool reached(DriveState s, DriveGoal goal) noexcept {
  return goal == DriveGoal::operation_enabled ? s == DriveState::operation_enabled
                                              : s == DriveState::switch_on_disabled;
}

}  // namespace sketchbot::hal::canopen
