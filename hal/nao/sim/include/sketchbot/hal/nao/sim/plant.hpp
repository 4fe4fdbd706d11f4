// A NAO body as the simulators (sketch-lola-sim, the DCM fake) model it: 25 position servos.
//
// Each joint follows its applied target after a transport delay of `delay_ticks` ticks, with a
// first-order response of time constant `time_constant_s` scaled by its stiffness and limited
// to its no-load speed; it stays inside its limits. Stiffness 0 leaves the joint where it is
// (the gears hold it). The applied stiffness is the commanded one times the temperature
// status's factor: 1 at status 0 and 1, 0.7 at 2, 0 at 3 (the robot cuts it). Encoders are
// 12-bit. Real-time safe: fixed-size state, no allocation. The delay and the time constant
// are guesses until measured on a robot (docs/nao.md).
#pragma once

#include <array>
#include <cstdint>

#include "sketchbot/hal/nao/joints.hpp"

namespace sketchbot::hal::nao::sim {

struct PlantOptions {
  double time_constant_s = 0.025;
  int delay_ticks = 1;  ///< 0..7
  std::array<double, kJointCount> min_rad{}, max_rad{}, max_speed_rad_s{};
  std::array<double, kJointCount> initial_rad{};
  /// The official limits and speeds (the arm's from the V5 URDF, the others' rounded), and a
  /// seated NAO's right arm bent in front of the body as the start.
  static PlantOptions nao();
};

class Plant {
 public:
  explicit Plant(const PlantOptions& o) noexcept;
  /// The newest command (position, stiffness per joint); the last one given before a tick is
  /// the tick's, and it acts delay_ticks ticks later.
  void command(const std::array<float, kJointCount>& position,
               const std::array<float, kJointCount>& stiffness) noexcept;
  /// Advances one tick of dt_s.
  void step(double dt_s) noexcept;

  std::array<std::uint8_t, kJointCount> status{};  ///< temperature status, set by the caller
  [[nodiscard]] const std::array<double, kJointCount>& position() const noexcept { return q_; }
  /// The measured angle: 12-bit encoder.
  [[nodiscard]] float measured(std::size_t i) const noexcept;
  [[nodiscard]] float applied_stiffness(std::size_t i) const noexcept;
  [[nodiscard]] double velocity(std::size_t i) const noexcept { return v_[i]; }

 private:
  PlantOptions o_;
  std::array<double, kJointCount> q_{}, v_{};
  struct Cmd {
    std::array<float, kJointCount> position{}, stiffness{};
  };
  std::array<Cmd, 8> ring_{};
  std::size_t head_ = 0;
  Cmd pending_{}, active_{};
};

}  // namespace sketchbot::hal::nao::sim
