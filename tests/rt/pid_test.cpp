// The PID against hand-computed responses: step, ramp, windup, clamps, filter, dt = 0.
#include <CppUTest/TestHarness.h>

#include <cmath>

#include "sketchbot/rt/pid.hpp"

using namespace sketchbot;
using namespace sketchbot::rt;

namespace {
config::PidGains gains(double kp, double ki, double kd, double ilim = 100, double olim = 100,
                       double fc = 0) {
  config::PidGains g;
  g.kp = kp;
  g.ki = ki;
  g.kd = kd;
  g.integral_limit = ilim;
  g.output_limit = olim;
  g.derivative_cutoff_hz = fc;
  return g;
}
}  // namespace

TEST_GROUP(Pid){};

TEST(Pid, ProportionalStepIsImmediateAndTheIntegralRampsLinearly) {
  Pid pid(gains(2.0, 0.5, 0.0));
  for (int k = 1; k <= 100; ++k) {
    const double u = pid.update(1.0, 0.0, 0.01);
    DOUBLES_EQUAL(2.0 + 0.5 * 0.01 * k, u, 1e-12);
  }
}

TEST(Pid, RampErrorGivesAQuadraticIntegral) {
  Pid pid(gains(0.0, 1.0, 0.0));
  double sum = 0;
  for (int k = 1; k <= 50; ++k) {
    const double e = 0.1 * k;
    sum += e * 0.01;
    DOUBLES_EQUAL(sum, pid.update(e, 0.1, 0.01), 1e-12);
  }
}

TEST(Pid, DerivativeUsesTheRateAndItsFilter) {
  Pid raw(gains(0, 0, 0.5));
  DOUBLES_EQUAL(0.5 * 3.0, raw.update(0.0, 3.0, 0.01), 1e-12);
  Pid filtered(gains(0, 0, 1.0, 100, 100, 10.0));
  filtered.update(0.0, 0.0, 0.01);  // seeds the filter at 0
  const double alpha = 1 - std::exp(-2 * M_PI * 10.0 * 0.01);
  DOUBLES_EQUAL(alpha * 1.0, filtered.update(0.0, 1.0, 0.01), 1e-12);
  DOUBLES_EQUAL(alpha + alpha * (1 - alpha), filtered.update(0.0, 1.0, 0.01), 1e-12);
}

TEST(Pid, OutputAndIntegralAreClampedSeparately) {
  Pid pid(gains(10.0, 100.0, 0.0, 0.3, 2.0));
  for (int k = 0; k < 100; ++k) pid.update(-5.0, 0.0, 0.01);
  DOUBLES_EQUAL(-2.0, pid.output(), 0);
  CHECK(pid.saturated());
  CHECK(std::abs(pid.integral()) <= 0.3);
}

TEST(Pid, NoWindupWhileSaturated) {
  // Saturated by a large error: the integral does not grow beyond what keeps the output at the
  // clamp, so when the error reverses the output leaves the clamp at once.
  Pid pid(gains(1.0, 10.0, 0.0, 100.0, 1.0));
  for (int k = 0; k < 500; ++k) pid.update(5.0, 0.0, 0.01);
  CHECK(pid.integral() < 0.2);
  const double u = pid.update(-0.5, 0.0, 0.01);
  CHECK(u < 0.0);
}

TEST(Pid, ZeroOrNegativeDtReturnsTheLastOutput) {
  Pid pid(gains(1.0, 1.0, 0.0));
  const double u = pid.update(0.4, 0.0, 0.01);
  DOUBLES_EQUAL(u, pid.update(100.0, 0.0, 0.0), 0);
  DOUBLES_EQUAL(u, pid.update(100.0, 0.0, -1.0), 0);
}

TEST(Pid, ResetStartsBumplessly) {
  Pid pid(gains(1.0, 1.0, 1.0, 100, 100, 20.0));
  for (int k = 0; k < 50; ++k) pid.update(1.0, 1.0, 0.01);
  pid.reset();
  DOUBLES_EQUAL(0, pid.integral(), 0);
  // The first update after reset takes the rate as it is (no filter transient from old state).
  DOUBLES_EQUAL(0.0 + 0.0 + 1.0 * 0.2, pid.update(0.0, 0.2, 0.01), 1e-12);
}
