#include "sketchbot/hal/canopen/cia402.hpp"

namespace sketchbot::hal::canopen {

const char* to_string(DriveState s) noexcept {
  switch (s) {
    case DriveState::not_ready_to_switch_on:
      return "Not ready to switch on";
    case DriveState::switch_on_disabled:
      return "Switch on disabled";
    case DriveState::ready_to_switch_on:
      return "Ready to switch on";
    case DriveState::switched_on:
      return "Switched on";
    case DriveState::operation_enabled:
      return "Operation enabled";
    case DriveState::quick_stop_active:
      return "Quick stop active";
    case DriveState::fault_reaction_active:
      return "Fault reaction active";
    case DriveState::fault:
      return "Fault";
  }
  return "?";
}

DriveState decode_statusword(std::uint16_t sw) noexcept {
  switch (sw & 0x4F) {
    case 0x00:
      return DriveState::not_ready_to_switch_on;
    case 0x40:
      return DriveState::switch_on_disabled;
    case 0x0F:
      return DriveState::fault_reaction_active;
    case 0x08:
      return DriveState::fault;
    default:
      break;
  }
  switch (sw & 0x6F) {
    case 0x21:
      return DriveState::ready_to_switch_on;
    case 0x23:
      return DriveState::switched_on;
    case 0x27:
      return DriveState::operation_enabled;
    case 0x07:
      return DriveState::quick_stop_active;
    default:
      break;
  }
  // Combinations CiA 402 does not define; a drive showing one is treated as faulted.
  return DriveState::fault;
}

std::uint16_t statusword_of(DriveState s) noexcept {
  switch (s) {
    case DriveState::not_ready_to_switch_on:
      return 0x0000;
    case DriveState::switch_on_disabled:
      return 0x0040;
    case DriveState::ready_to_switch_on:
      return 0x0031;
    case DriveState::switched_on:
      return 0x0033;
    case DriveState::operation_enabled:
      return 0x0037;
    case DriveState::quick_stop_active:
      return 0x0017;
    case DriveState::fault_reaction_active:
      return 0x001F;
    case DriveState::fault:
      return 0x0008;
  }
  return 0x0008;
}

std::uint16_t next_controlword(DriveState s, DriveGoal goal, std::uint16_t last_sent) noexcept {
  if (s == DriveState::fault) {
    // Fault reset acts on the rising edge of bit 7: after a 0x80, first take it low again.
    return (last_sent & controlword::fault_reset) != 0 ? controlword::disable_voltage
                                                       : controlword::fault_reset;
  }
  if (goal == DriveGoal::operation_enabled) {
    switch (s) {
      case DriveState::switch_on_disabled:
        return controlword::shutdown;
      case DriveState::ready_to_switch_on:
        return controlword::switch_on;
      case DriveState::switched_on:
      case DriveState::operation_enabled:
        return controlword::enable_operation;
      default:  // not ready (the drive moves on by itself), quick stop, fault reaction
        return controlword::disable_voltage;
    }
  }
  switch (s) {
    case DriveState::operation_enabled:
      return controlword::switch_on;  // Disable operation: the drive stops, then holds off
    case DriveState::switched_on:
      return controlword::shutdown;
    default:  // ready, quick stop active (→ switch on disabled), not ready, fault reaction
      return controlword::disable_voltage;
  }
}

}  // namespace sketchbot::hal::canopen
