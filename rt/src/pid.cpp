#include "sketchbot/rt/pid.hpp"

#include <cmath>
#include <numbers>

namespace sketchbot::rt {
namespace {
double clamp(double x, double lim) noexcept {
  return x < -lim ? -lim : (x > lim ? lim : x);
}
}  // namespace

double Pid::update(double e, double e_dot, double dt, double ff) noexcept {
  if (!(dt > 0)) return output_;
  // Derivative filter (first-order low-pass, exact discretisation).
  if (!started_ || g_.derivative_cutoff_hz <= 0) {
    d_filtered_ = e_dot;
  } else {
    const double alpha = 1.0 - std::exp(-2.0 * std::numbers::pi * g_.derivative_cutoff_hz * dt);
    d_filtered_ += alpha * (e_dot - d_filtered_);
  }
  started_ = true;
  const double lim = g_.output_limit > 0 ? g_.output_limit : INFINITY;
  const double p_d_ff = g_.kp * e + g_.kd * d_filtered_ + ff;
  // Conditional integration: integrate unless the output is saturated and the error would
  // drive the integral further into the saturation.
  const double step = g_.ki * e * dt;
  const double trial = p_d_ff + integral_;
  const bool pushing_out = (trial >= lim && step > 0) || (trial <= -lim && step < 0);
  if (!pushing_out) integral_ = clamp(integral_ + step, g_.integral_limit);
  const double u = p_d_ff + integral_;
  saturated_ = std::abs(u) > lim;
  output_ = clamp(u, lim);
  return output_;
}

}  // namespace sketchbot::rt
