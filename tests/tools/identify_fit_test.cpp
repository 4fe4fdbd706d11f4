// sketch-calibrate identify's fits (tools/identify/identify_fit.hpp) against records whose
// answer is known: an MIT actuator simulated by hal/mit/sim's own model (RK4, its impedance
// law, a 12-bit encoder) under a chirp, a discrete servo with a known delay and pole, and
// closed forms.
#include "identify/identify_fit.hpp"

#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <vector>

#include "sketchbot/hal/mit/sim/actuator_model.hpp"

using namespace sketchbot;
using namespace sketchbot::tools::identify;

namespace {

constexpr double kT = 0.01;

// A chirp 0.2 → 4 Hz around q0 as identify drives it (amplitude capped to 1.5 rad/s).
double chirp(double t, double d, double a) {
  const double f = 0.2 + 3.8 * t / d;
  const double ramp = std::min({1.0, t / 0.5, (d - t) / 0.5});
  const double env = ramp <= 0 ? 0 : 0.5 - 0.5 * std::cos(std::numbers::pi * ramp);
  return env * std::min(a, 1.5 / (2 * std::numbers::pi * f)) *
         std::sin(2 * std::numbers::pi * (0.2 * t + 0.5 * 3.8 * t * t / d));
}

struct Actuator {
  std::vector<double> q, tau;
};

// The actuator under its MIT law, the reference sent once a period; each reading is the
// state (and the old law's torque) just before the next command acts, as the simulator's
// reply carries it.
Actuator simulate(const hal::mit::sim::ActuatorParams& p, double kp, double kd, double q0) {
  hal::mit::sim::ActuatorModel m(p, q0);
  Actuator out;
  hal::mit::sim::MitLaw law{q0, 0, kp, kd, 0};
  const double d = 8;
  for (int k = 0; k * kT < d; ++k) {
    const double t = k * kT;
    out.q.push_back(m.measured_position_rad());
    out.tau.push_back(m.motor_torque_nm(law));
    const double h = 1e-4;
    law.p_des = q0 + chirp(t, d, 0.12);
    law.v_des = (chirp(t + h, d, 0.12) - chirp(t - h, d, 0.12)) / (2 * h);
    law.t_ff = p.gravity_nm * std::sin(law.p_des - p.gravity_zero_rad);
    m.step(law, kT, 0.001);
  }
  return out;
}

}  // namespace

TEST_GROUP(IdentifyFit){};

TEST(IdentifyFit, TheZeroPhaseLowPassKeepsASlowSineInPlaceAndStopsAFastOne) {
  std::vector<double> slow, fast;
  for (int k = 0; k < 1000; ++k) {
    slow.push_back(std::sin(2 * std::numbers::pi * 1.0 * k * kT));
    fast.push_back(std::sin(2 * std::numbers::pi * 30.0 * k * kT));
  }
  const auto s = zero_phase_lowpass(slow, kT, 8);
  const auto f = zero_phase_lowpass(fast, kT, 8);
  double worst = 0, fast_peak = 0;
  for (std::size_t k = 100; k < 900; ++k) {
    worst = std::max(worst, std::abs(s[k] - slow[k]));
    fast_peak = std::max(fast_peak, std::abs(f[k]));
  }
  CHECK(worst < 0.01);  // no lag: the sine filtered lies on itself
  CHECK(fast_peak < 0.01);
}

TEST(IdentifyFit, AnMitActuatorsModelComesBackFromItsChirp) {
  hal::mit::sim::ActuatorParams p;
  p.inertia_kg_m2 = 0.008;
  p.viscous_nm_s_rad = 0.06;
  p.coulomb_nm = 0.009;
  p.torque_limit_nm = 2;
  p.gravity_nm = 0.36;
  p.gravity_zero_rad = 1.5708;
  p.encoder_counts_per_rev = 4096;
  const Actuator a = simulate(p, 8.0, 0.3, 0.9);
  EffortFitOptions o;
  o.gravity = true;
  o.gravity_zero_rad = 1.5708;
  o.law_kp = 8.0;
  o.law_kd = 0.3;
  const EffortFit f = fit_effort(a.q, a.tau, kT, o);
  DOUBLES_EQUAL(0.008, f.inertia_kg_m2, 0.0004);  // 5 %
  DOUBLES_EQUAL(0.36, f.gravity_nm, 0.01);
  DOUBLES_EQUAL(0.06, f.viscous_nm_s_rad, 0.012);  // 20 %: it trades with the Coulomb term
  CHECK(f.coulomb_nm > 0.002 && f.coulomb_nm < 0.015);
  CHECK(f.r2 > 0.99);
  // Without the law's change over the cycle taken out, the record reads lighter and less
  // damped by kd·T/2 and kp·T/2: the correction is what makes it right.
  o.law_kp = o.law_kd = 0;
  const EffortFit raw = fit_effort(a.q, a.tau, kT, o);
  DOUBLES_EQUAL(0.008 - 0.3 * kT / 2, raw.inertia_kg_m2, 0.0004);
  CHECK(raw.viscous_nm_s_rad < 0.04);
}

TEST(IdentifyFit, AJointThatDoesNotMoveIsNotFitted) {
  const std::vector<double> q(800, 0.3), tau(800, 0.1);
  auto throws = [](auto&& f) {
    try {
      f();
    } catch (const std::invalid_argument&) {
      return true;
    }
    return false;
  };
  CHECK(throws([&] { (void)fit_effort(q, tau, kT, EffortFitOptions{}); }));
  CHECK(throws([&] { (void)fit_servo(q, q, kT, 4); }));
}

TEST(IdentifyFit, AServosDelayPoleAndRampLagComeBack) {
  // q[k] = a·q[k−1] + (1 − a)·u[k−3]: delay 3, time constant −T/ln a, DC gain 1, and a ramp
  // answered (3 + a/(1 − a)) periods behind.
  const double a = 0.7;
  std::vector<double> u, q(1200, 0.0);
  for (int k = 0; k < 1200; ++k) u.push_back(0.1 * std::sin(0.02 * k) + 0.05 * std::sin(0.13 * k));
  for (std::size_t k = 3; k < q.size(); ++k) q[k] = a * q[k - 1] + (1 - a) * u[k - 3];
  const ServoFit f = fit_servo(u, q, kT, 6);
  LONGS_EQUAL(3, f.delay_cycles);
  DOUBLES_EQUAL(-kT / std::log(a), f.time_constant_s, 1e-6);
  DOUBLES_EQUAL(1.0, f.dc_gain, 1e-9);
  DOUBLES_EQUAL((3 + a / (1 - a)) * kT, f.ramp_lag_s, 1e-6);
  CHECK(f.residual_rms_rad < 1e-9);
}

TEST(IdentifyFit, TheServoGainIsTheWeightOverTheMeanOffsetAndFrictionTheHalfDifference) {
  // k = 13 N·m/rad, weight −0.3 N·m, friction 0.04 N·m: from above the joint stops higher.
  const double k = 13, g = -0.3, c = 0.04;
  const GainFit f = fit_servo_gain((g + c) / k, (g - c) / k, g, 0.05);
  CHECK(f.ok);
  DOUBLES_EQUAL(k, f.gain_nm_rad, 1e-9);
  DOUBLES_EQUAL(c, f.coulomb_nm, 1e-9);
  CHECK(!fit_servo_gain(0.001, 0.0, 0.01, 0.05).ok);    // too light to say
  CHECK(!fit_servo_gain(0.002, 0.001, -0.3, 0.05).ok);  // gives way against its weight
}

TEST(IdentifyFit, TheBestLeadIsTheParabolasVertex) {
  std::vector<double> leads, rms;
  for (int i = 0; i <= 10; ++i) {
    leads.push_back(0.005 * i);
    rms.push_back(0.2 + 400 * std::pow(0.005 * i - 0.0172, 2));
  }
  DOUBLES_EQUAL(0.0172, best_lead(leads, rms), 1e-9);
  // At an end of the grid: that end.
  rms.assign(leads.size(), 0);
  for (std::size_t i = 0; i < leads.size(); ++i) rms[i] = 1.0 - leads[i];
  DOUBLES_EQUAL(0.05, best_lead(leads, rms), 1e-12);
}

TEST(IdentifyFit, TheFastestWithinTheErrorIsInterpolatedOrSaidUnbounded) {
  const std::vector<double> v = {0.02, 0.05, 0.1, 0.2}, a = {0.1, 0.4, 1.6, 6.4};
  // 0.3 mm is crossed halfway from 0.1 (0.25 mm) to 0.2 m/s (0.35 mm).
  const SpeedLimit l = fastest_within(v, a, {0.2, 0.22, 0.25, 0.35}, 0.3);
  CHECK(l.bounded);
  DOUBLES_EQUAL(0.15, l.speed, 1e-12);
  DOUBLES_EQUAL(4.0, l.accel, 1e-12);
  const SpeedLimit all = fastest_within(v, a, {0.2, 0.2, 0.2, 0.2}, 0.3);
  CHECK(!all.bounded);
  DOUBLES_EQUAL(0.2, all.speed, 0);
  DOUBLES_EQUAL(0.0, fastest_within(v, a, {0.4, 0.5, 0.6, 0.7}, 0.3).speed, 0);
}
