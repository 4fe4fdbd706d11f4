#include "sketchbot/hal/nao/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

namespace sketchbot::hal::nao::sim {

PlantOptions PlantOptions::nao() {
  PlantOptions o;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    o.min_rad[i] = -2.0857;
    o.max_rad[i] = 2.0857;
    o.max_speed_rad_s[i] = 7.0;
  }
  auto set = [&](std::string_view name, double lo, double hi, double speed) {
    const auto i = static_cast<std::size_t>(joint_index(name));
    o.min_rad[i] = lo;
    o.max_rad[i] = hi;
    o.max_speed_rad_s[i] = speed;
  };
  // The right arm (V5 URDF; the same on V6) and hands.
  set("RShoulderPitch", -2.08567, 2.08567, 8.26797);
  set("RShoulderRoll", -1.32645, 0.314159, 7.19407);
  set("RElbowYaw", -2.08567, 2.08567, 8.26797);
  set("RElbowRoll", 0.0349066, 1.54462, 7.19407);
  set("RWristYaw", -1.82387, 1.82387, 24.6229);
  set("RHand", 0.0, 1.0, 8.33);
  set("LShoulderRoll", -0.314159, 1.32645, 7.19407);
  set("LElbowRoll", -1.54462, -0.0349066, 7.19407);
  set("LWristYaw", -1.82387, 1.82387, 24.6229);
  set("LHand", 0.0, 1.0, 8.33);
  // A seated NAO's right arm, bent in front of the body.
  o.initial_rad[static_cast<std::size_t>(joint_index("RShoulderPitch"))] = 1.0;
  o.initial_rad[static_cast<std::size_t>(joint_index("RShoulderRoll"))] = -0.3;
  o.initial_rad[static_cast<std::size_t>(joint_index("RElbowRoll"))] = 0.8;
  return o;
}

Plant::Plant(const PlantOptions& o) noexcept : o_(o), q_(o.initial_rad) {
  o_.delay_ticks = std::clamp(o_.delay_ticks, 0, static_cast<int>(ring_.size()) - 1);
  for (std::size_t i = 0; i < kJointCount; ++i) {
    pending_.position[i] = static_cast<float>(q_[i]);
  }
  active_ = pending_;
  for (Cmd& c : ring_) c = pending_;
}

void Plant::command(const std::array<float, kJointCount>& position,
                    const std::array<float, kJointCount>& stiffness) noexcept {
  pending_.position = position;
  pending_.stiffness = stiffness;
}

float Plant::applied_stiffness(std::size_t i) const noexcept {
  static constexpr std::array<float, 4> kFactor = {1.0f, 1.0f, 0.7f, 0.0f};
  const float s = std::clamp(active_.stiffness[i], 0.0f, 1.0f);
  return s * kFactor[std::min<std::size_t>(status[i], 3)];
}

float Plant::measured(std::size_t i) const noexcept {
  constexpr double lsb = 2 * std::numbers::pi / 4096;
  return static_cast<float>(std::round(q_[i] / lsb) * lsb);
}

void Plant::step(double dt_s) noexcept {
  // The delay line: this tick's newest command goes in, the one delay_ticks old acts.
  ring_[head_] = pending_;
  active_ = ring_[(head_ + ring_.size() - static_cast<std::size_t>(o_.delay_ticks)) % ring_.size()];
  head_ = (head_ + 1) % ring_.size();
  for (std::size_t i = 0; i < kJointCount; ++i) {
    const double s = applied_stiffness(i);
    const double target =
        std::clamp(static_cast<double>(active_.position[i]), o_.min_rad[i], o_.max_rad[i]);
    double v = s * (target - q_[i]) / o_.time_constant_s;
    const double vmax = o_.max_speed_rad_s[i];
    v = std::clamp(v, -vmax, vmax);
    // Do not overshoot the target within the tick.
    double dq = v * dt_s;
    if (std::abs(dq) > std::abs(target - q_[i])) dq = target - q_[i];
    q_[i] = std::clamp(q_[i] + dq, o_.min_rad[i], o_.max_rad[i]);
    v_[i] = dt_s > 0 ? dq / dt_s : 0.0;
  }
}

}  // namespace sketchbot::hal::nao::sim
