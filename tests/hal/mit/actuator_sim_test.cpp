// The actuator model against the analytic solutions of its own equations, and the simulated
// actuators' protocol behaviour and faults on the in-process bus.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <vector>

#include "sketchbot/hal/can/inprocess_bus.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

using namespace sketchbot::hal;
using namespace sketchbot::hal::can;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::mit::sim;

namespace {

ActuatorParams linear(double J, double b) {
  ActuatorParams p;
  p.inertia_kg_m2 = J;
  p.viscous_nm_s_rad = b;
  p.coulomb_nm = 0;
  p.torque_limit_nm = 1e9;
  return p;
}

}  // namespace

TEST_GROUP(ActuatorModel){};

TEST(ActuatorModel, ConstantTorqueAgainstViscousFrictionMatchesTheExponential) {
  const double J = 0.01, b = 0.05, tau = 0.2;
  ActuatorModel m(linear(J, b), 0.3);
  MitLaw law;
  law.t_ff = tau;
  for (int k = 1; k <= 100; ++k) {
    m.step(law, 0.01, 0.0005);
    const double t = 0.01 * k;
    const double e = std::exp(-b * t / J);
    DOUBLES_EQUAL(tau / b * (1 - e), m.velocity_rad_s(), 1e-9);
    DOUBLES_EQUAL(0.3 + tau / b * (t - J / b * (1 - e)), m.position_rad(), 1e-9);
  }
}

TEST(ActuatorModel, PdStepMatchesTheDampedOscillator) {
  // J p'' + (b + kd) p' + kp p = kp p_des, from rest at 0: underdamped.
  const double J = 0.004, b = 0.02, kp = 8.0, kd = 0.05, target = 0.5;
  ActuatorModel m(linear(J, b), 0.0);
  const MitLaw law{target, 0, kp, kd, 0};
  const double wn = std::sqrt(kp / J);
  const double zeta = (b + kd) / (2 * std::sqrt(kp * J));
  CHECK(zeta < 1);
  const double wd = wn * std::sqrt(1 - zeta * zeta);
  double max_err = 0;
  for (int k = 1; k <= 200; ++k) {
    m.step(law, 0.005, 0.0002);
    const double t = 0.005 * k;
    const double env = std::exp(-zeta * wn * t);
    const double p =
        target *
        (1 - env * (std::cos(wd * t) + zeta / std::sqrt(1 - zeta * zeta) * std::sin(wd * t)));
    max_err = std::max(max_err, std::abs(m.position_rad() - p));
  }
  CHECK(max_err < 1e-7);
}

TEST(ActuatorModel, TorqueLimitMakesAStiffLawAConstantTorque) {
  ActuatorParams p = linear(0.01, 0.05);
  p.torque_limit_nm = 0.1;
  ActuatorModel m(p, 0.0);
  const MitLaw law{10.0, 0, 500, 0, 0};  // wants 5000 N·m, gets 0.1
  m.step(law, 0.2, 0.0005);
  const double e = std::exp(-0.05 * 0.2 / 0.01);
  DOUBLES_EQUAL(0.1 / 0.05 * (1 - e), m.velocity_rad_s(), 1e-9);
  DOUBLES_EQUAL(0.1, m.motor_torque_nm(law), 0);
}

TEST(ActuatorModel, StaticFrictionHoldsBelowAndSlipsAbove) {
  ActuatorParams p = linear(0.01, 0.0);
  p.coulomb_nm = 0.05;
  ActuatorModel held(p, 0.0);
  held.step(MitLaw{0, 0, 0, 0, 0.049}, 1.0, 0.001);
  DOUBLES_EQUAL(0, held.position_rad(), 0);
  ActuatorModel slips(p, 0.0);
  slips.step(MitLaw{0, 0, 0, 0, 0.07}, 0.5, 0.001);
  // a = (0.07 - 0.05)/0.01 = 2 rad/s²
  DOUBLES_EQUAL(0.5 * 2 * 0.25, slips.position_rad(), 1e-9);
  DOUBLES_EQUAL(1.0, slips.velocity_rad_s(), 1e-9);
  // Released, friction stops it and it stays stopped (no reversal).
  slips.step(MitLaw{}, 1.0, 0.001);
  DOUBLES_EQUAL(0, slips.velocity_rad_s(), 0);
  const double stopped_at = slips.position_rad();
  slips.step(MitLaw{}, 1.0, 0.001);
  DOUBLES_EQUAL(stopped_at, slips.position_rad(), 0);
}

TEST(ActuatorModel, GravitySettlesWhereTheSpringBalancesIt) {
  ActuatorParams p = linear(0.004, 0.05);
  p.gravity_nm = 0.24;
  p.gravity_zero_rad = 1.5708;
  ActuatorModel m(p, 0.0);
  const MitLaw law{0.0, 0, 2.0, 0.1, 0};
  m.step(law, 10.0, 0.0005);
  // Balance: kp·(0 − x) − G·sin(x − p_g) = 0, solved by Newton here.
  double x = 0;
  for (int i = 0; i < 50; ++i) {
    const double f = -2.0 * x - 0.24 * std::sin(x - 1.5708);
    const double df = -2.0 - 0.24 * std::cos(x - 1.5708);
    x -= f / df;
  }
  DOUBLES_EQUAL(x, m.position_rad(), 1e-6);
  CHECK(x > 0.1);  // gravity pulled it down towards +90°
}

TEST(ActuatorModel, EncoderQuantisesThePosition) {
  ActuatorParams p = linear(0.01, 0.05);
  p.encoder_counts_per_rev = 4096;
  const double count = 2 * M_PI / 4096;
  ActuatorModel m(p, 10.4 * count);
  DOUBLES_EQUAL(10 * count, m.measured_position_rad(), 1e-15);
  DOUBLES_EQUAL(10.4 * count, m.position_rad(), 1e-15);
}

// ---------------------------------------------------------------------------------------

TEST_GROUP(ActuatorSim) {
  VirtualClock clock;
  std::unique_ptr<InProcessBus> bus;
  std::unique_ptr<ActuatorSimulator> sim;
  InProcessEndpoint* host = nullptr;
  MitRanges ranges;

  void setup() override {
    std::vector<SimJoint> joints(2);
    joints[0].name = "a";
    joints[0].can_id = 1;
    joints[1].name = "b";
    joints[1].can_id = 2;
    for (auto& j : joints) {
      j.params = linear(0.01, 0.05);
      j.ranges = ranges;
      j.initial_position_rad = 0.25;
    }
    sim = std::make_unique<ActuatorSimulator>(joints, 0.0005, clock);
    bus = std::make_unique<InProcessBus>(clock);
    const auto f = sim->command_filters();
    sim->connect(bus->attach(f, false, sim.get()));
    host = &bus->attach({}, true);
  }
  // Sends `f` and returns the replies it produced.
  std::vector<Frame> exchange(const Frame& f) {
    host->send(f);
    std::vector<Frame> out;
    RxFrame rx;
    while (host->receive(rx, 0) == RxStatus::frame) out.push_back(rx.frame);
    return out;
  }
  Frame command(std::uint32_t id, double t_ff) {
    Frame f{};
    encode_command(id, MitCommand{0, 0, 0, 0, t_ff}, ranges, f);
    return f;
  }
  MitReply decoded(const Frame& f) {
    MitReply r;
    CHECK(decode_reply(f, ranges, MitVariant::cubemars, r) == DecodeStatus::ok);
    return r;
  }
};

TEST(ActuatorSim, AnswersEveryFrameWithItsIdAndState) {
  const auto r = exchange(make_special(2, MitSpecial::enter_motor_mode));
  LONGS_EQUAL(1, r.size());
  LONGS_EQUAL(0, frame_id(r[0]));
  const MitReply m = decoded(r[0]);
  LONGS_EQUAL(2, m.motor_id);
  DOUBLES_EQUAL(0.25, m.position_rad, lsb(ranges.position_rad, 16));
  CHECK(sim->motor_mode(1));
  CHECK(!sim->motor_mode(0));
}

TEST(ActuatorSim, ACommandActsUntilTheNextAndShowsInItsReply) {
  exchange(make_special(1, MitSpecial::enter_motor_mode));
  const auto first = exchange(command(1, 0.2));
  DOUBLES_EQUAL(0, decoded(first[0]).velocity_rad_s, lsb(ranges.velocity_rad_s, 12));
  clock.advance_ns(10'000'000);
  const auto second = exchange(command(1, 0.2));
  const double e = std::exp(-0.05 * 0.01 / 0.01);
  const double t_ff = decoded(first[0]).torque_nm;  // 0: nothing applied yet
  DOUBLES_EQUAL(0, t_ff, lsb(ranges.torque_nm, 12));
  const double applied = 0.2 - std::fmod(0.2 - ranges.torque_nm.min, lsb(ranges.torque_nm, 12));
  DOUBLES_EQUAL(applied / 0.05 * (1 - e), decoded(second[0]).velocity_rad_s,
                lsb(ranges.velocity_rad_s, 12));
  DOUBLES_EQUAL(applied / 0.05 * (1 - e), sim->model(0).velocity_rad_s(), 1e-9);
}

TEST(ActuatorSim, CommandsOutsideMotorModeAreAnsweredNotApplied) {
  const auto r = exchange(command(1, 0.5));
  LONGS_EQUAL(1, r.size());
  clock.advance_ns(100'000'000);
  exchange(command(1, 0.5));
  DOUBLES_EQUAL(0.25, sim->model(0).position_rad(), 0);
}

TEST(ActuatorSim, ZeroIsHonouredOnlyOutsideMotorMode) {
  exchange(make_special(1, MitSpecial::enter_motor_mode));
  exchange(make_special(1, MitSpecial::set_zero));
  DOUBLES_EQUAL(0.25, decoded(exchange(command(1, 0))[0]).position_rad, 1e-3);
  exchange(make_special(1, MitSpecial::exit_motor_mode));
  exchange(make_special(1, MitSpecial::set_zero));
  DOUBLES_EQUAL(0.0, decoded(exchange(command(1, 0))[0]).position_rad,
                lsb(ranges.position_rad, 16));
}

TEST(ActuatorSim, SilentJointAnswersNothingFromItsNthFrame) {
  sim->inject(Fault{FaultKind::silent, 0, {3, 0}, 0});
  LONGS_EQUAL(1, exchange(command(1, 0)).size());
  LONGS_EQUAL(1, exchange(command(1, 0)).size());
  LONGS_EQUAL(0, exchange(command(1, 0)).size());
  LONGS_EQUAL(1, exchange(command(2, 0)).size());  // the other joint is fine
}

TEST(ActuatorSim, GarbageNanAndWrongIdReplies) {
  sim->inject(Fault{FaultKind::garbage, 0, {0, 0}, 0});
  sim->inject(Fault{FaultKind::nan, 1, {2, 0}, 0});
  const auto g = exchange(command(1, 0));
  LONGS_EQUAL(3, g[0].len);
  MitReply m;
  CHECK(decode_reply(g[0], ranges, MitVariant::cubemars, m) == DecodeStatus::bad_length);
  CHECK(!decoded(exchange(command(2, 0))[0]).saturated());
  const MitReply n = decoded(exchange(command(2, 0))[0]);
  CHECK(n.saturated());
  LONGS_EQUAL(0, n.raw_position);
  sim->clear_faults();
  sim->inject(Fault{FaultKind::wrong_id, 0, {0, 0}, 0});
  LONGS_EQUAL(0x81, decoded(exchange(command(1, 0))[0]).motor_id);
}

TEST(ActuatorSim, LateRepliesLeaveAfterTheirDelay) {
  sim->inject(Fault{FaultKind::late, 0, {0, 0}, 15'000'000});
  LONGS_EQUAL(0, exchange(command(1, 0)).size());
  clock.advance_ns(10'000'000);
  LONGS_EQUAL(0, exchange(command(2, 0)).size() - 1);  // only joint b's own reply
  clock.advance_ns(10'000'000);
  sim->poll();
  RxFrame rx;
  CHECK(host->receive(rx, 0) == RxStatus::frame);
  LONGS_EQUAL(1, decoded(rx.frame).motor_id);
}

TEST(ActuatorSim, StuckEncoderFreezesThePositionWhileTheJointMoves) {
  exchange(make_special(1, MitSpecial::enter_motor_mode));
  sim->inject(Fault{FaultKind::stuck_encoder, 0, {3, 0}, 0});
  exchange(command(1, 0.3));
  clock.advance_ns(10'000'000);
  const MitReply frozen = decoded(exchange(command(1, 0.3))[0]);  // frame 3: the fault starts
  for (int i = 0; i < 20; ++i) {
    clock.advance_ns(10'000'000);
    const MitReply r = decoded(exchange(command(1, 0.3))[0]);
    LONGS_EQUAL(frozen.raw_position, r.raw_position);
    DOUBLES_EQUAL(0, r.velocity_rad_s, lsb(ranges.velocity_rad_s, 12));
  }
  CHECK(sim->model(0).position_rad() > frozen.position_rad + 0.3);
}

TEST(ActuatorSim, BusOffSendsAnErrorFrameGoesQuietAndRestarts) {
  sim->inject(Fault{FaultKind::bus_off, -1, {2, 0}, 50'000'000});
  LONGS_EQUAL(1, exchange(command(1, 0)).size());
  const auto off = exchange(command(1, 0));
  LONGS_EQUAL(1, off.size());
  CHECK(decode_error_frame(off[0]).bus_off);
  LONGS_EQUAL(0, exchange(command(2, 0)).size());
  clock.advance_ns(60'000'000);
  sim->poll();
  RxFrame rx;
  CHECK(host->receive(rx, 0) == RxStatus::frame);
  CHECK(decode_error_frame(rx.frame).restarted);
  LONGS_EQUAL(1, exchange(command(2, 0)).size());
}
