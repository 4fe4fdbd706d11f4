// A motor + link model of one MIT-protocol actuator, in the actuator's output coordinates.
//
//   J·a = τ_m − b·v − τ_c + τ_g(p),   τ_m = clamp(kp·(p_des − p) + kd·(v_des − v) + τ_ff, ±τ_max)
//   τ_c = c·sign(v) while moving; at rest the joint sticks while |τ_m + τ_g| ≤ c
//   τ_g = −G·sin(p − p_g)  (a pendulum load; G = 0 for none)
// Integration: classical RK4 in sub-steps of at most `substep_s`; the MIT law is evaluated at
// every stage (the firmware runs it at 40 kHz). The measured position is the true one
// quantised to the encoder (counts per revolution; 0 = ideal). Real-time safe.
#pragma once

#include <cstdint>

namespace sketchbot::hal::mit::sim {

struct ActuatorParams {
  double inertia_kg_m2 = 0.01;     ///< J, rotor + link at the output
  double viscous_nm_s_rad = 0.01;  ///< b
  double coulomb_nm = 0;           ///< c
  double torque_limit_nm = 1;      ///< τ_max
  double gravity_nm = 0;           ///< G
  double gravity_zero_rad = 0;     ///< p_g: where gravity pulls towards
  std::uint32_t encoder_counts_per_rev = 0;
};

/// The impedance law's set-points and gains (what an MIT command carries).
struct MitLaw {
  double p_des = 0;
  double v_des = 0;
  double kp = 0;
  double kd = 0;
  double t_ff = 0;
};

class ActuatorModel {
 public:
  ActuatorModel() = default;
  ActuatorModel(const ActuatorParams& p, double position_rad) noexcept
      : params_(p), position_(position_rad) {}

  /// Advances by dt seconds under `law`.
  void step(const MitLaw& law, double dt, double substep_s) noexcept;

  [[nodiscard]] double position_rad() const noexcept { return position_; }
  /// A hand moves the actuator: it is where it is put, at that speed.
  void put(double position_rad, double velocity_rad_s) noexcept {
    position_ = position_rad;
    velocity_ = velocity_rad_s;
  }
  [[nodiscard]] double velocity_rad_s() const noexcept { return velocity_; }
  /// The motor torque the law applies now (clamped).
  [[nodiscard]] double motor_torque_nm(const MitLaw& law) const noexcept;
  /// The position the encoder reports.
  [[nodiscard]] double measured_position_rad() const noexcept;
  [[nodiscard]] const ActuatorParams& params() const noexcept { return params_; }

 private:
  [[nodiscard]] double accel(const MitLaw& law, double p, double v,
                             double coulomb_sign) const noexcept;
  void substep(const MitLaw& law, double h) noexcept;

  ActuatorParams params_;
  double position_ = 0;
  double velocity_ = 0;
};

}  // namespace sketchbot::hal::mit::sim
