#include "sketchbot/hal/mit/sim/actuator_model.hpp"

#include <cmath>
#include <numbers>

namespace sketchbot::hal::mit::sim {
namespace {
double clamp(double x, double lim) noexcept {
  return x < -lim ? -lim : (x > lim ? lim : x);
}
}  // namespace

double ActuatorModel::motor_torque_nm(const MitLaw& law) const noexcept {
  return clamp(law.kp * (law.p_des - position_) + law.kd * (law.v_des - velocity_) + law.t_ff,
               params_.torque_limit_nm);
}

double ActuatorModel::accel(const MitLaw& law, double p, double v,
                            double coulomb_sign) const noexcept {
  const double tau_m = clamp(law.kp * (law.p_des - p) + law.kd * (law.v_des - v) + law.t_ff,
                             params_.torque_limit_nm);
  const double tau_g =
      params_.gravity_nm != 0 ? -params_.gravity_nm * std::sin(p - params_.gravity_zero_rad) : 0.0;
  const double tau =
      tau_m + tau_g - params_.viscous_nm_s_rad * v - params_.coulomb_nm * coulomb_sign;
  return tau / params_.inertia_kg_m2;
}

void ActuatorModel::substep(const MitLaw& law, double h) noexcept {
  double sign = 0;
  if (params_.coulomb_nm > 0) {
    if (velocity_ == 0) {
      const double tau_m = motor_torque_nm(law);
      const double tau_g = -params_.gravity_nm * std::sin(position_ - params_.gravity_zero_rad);
      const double drive = tau_m + tau_g;
      if (std::abs(drive) <= params_.coulomb_nm) return;  // static friction holds
      sign = drive > 0 ? 1.0 : -1.0;
    } else {
      sign = velocity_ > 0 ? 1.0 : -1.0;
    }
  }
  const double p = position_;
  const double v = velocity_;
  const double a1 = accel(law, p, v, sign);
  const double v2 = v + 0.5 * h * a1;
  const double a2 = accel(law, p + 0.5 * h * v, v2, sign);
  const double v3 = v + 0.5 * h * a2;
  const double a3 = accel(law, p + 0.5 * h * v2, v3, sign);
  const double v4 = v + h * a3;
  const double a4 = accel(law, p + h * v3, v4, sign);
  position_ = p + h / 6.0 * (v + 2 * v2 + 2 * v3 + v4);
  velocity_ = v + h / 6.0 * (a1 + 2 * a2 + 2 * a3 + a4);
  // Friction cannot reverse the motion within a step: stop at the zero crossing.
  if (sign != 0 && velocity_ * sign < 0) velocity_ = 0;
}

void ActuatorModel::step(const MitLaw& law, double dt, double substep_s) noexcept {
  if (!(dt > 0)) return;
  const double h_max = substep_s > 0 ? substep_s : dt;
  const int n = static_cast<int>(std::ceil(dt / h_max - 1e-9));
  const int steps = n < 1 ? 1 : (n > 100000 ? 100000 : n);
  const double h = dt / steps;
  for (int i = 0; i < steps; ++i) substep(law, h);
}

double ActuatorModel::measured_position_rad() const noexcept {
  if (params_.encoder_counts_per_rev == 0) return position_;
  const double count = 2 * std::numbers::pi / params_.encoder_counts_per_rev;
  return std::round(position_ / count) * count;
}

}  // namespace sketchbot::hal::mit::sim
