// The NAO's buttons that sketchbot reads (hal::button bits in JointState::buttons): the chest
// button and the head's three touch sensors, where LoLA's Touch array and the DCM's keys have
// them; and a scripted press for the simulators ("head-front@12.5", "chest@3:2.5").
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backend.hpp"

namespace sketchbot::hal::nao {

struct NaoButton {
  const char* word;     ///< as --press names it
  std::uint8_t bit;     ///< hal::button
  std::size_t touch;    ///< its index in LoLA's Touch array
  const char* dcm_key;  ///< its DCM key (under Device/SubDeviceList/)
};
inline constexpr std::array<NaoButton, 4> kNaoButtons = {{
    {"chest", button::chest, 0, "ChestBoard/Button/Sensor/Value"},
    {"head-front", button::head_front, 1, "Head/Touch/Front/Sensor/Value"},
    {"head-middle", button::head_middle, 2, "Head/Touch/Middle/Sensor/Value"},
    {"head-rear", button::head_rear, 3, "Head/Touch/Rear/Sensor/Value"},
}};

/// A sensor reads as pressed above this (LoLA and the DCM give 0 or 1).
inline constexpr float kPressedAbove = 0.5f;

/// A simulated press: the button, when (seconds from the simulator's start: the first
/// client's first packet for sketch-lola-sim, the DCM fake's first cycle) and for how long.
struct ButtonPress {
  std::uint8_t bit = 0;
  double at_s = 0;
  double hold_s = 0.2;
};

/// "BUTTON@T[:HOLD]" (head-front@12.5, chest@3:2.5), or why not.
Result<ButtonPress> parse_press(std::string_view spec);

/// The buttons the presses hold down at time t.
std::uint8_t pressed_at(const std::vector<ButtonPress>& presses, double t_s) noexcept;

}  // namespace sketchbot::hal::nao
