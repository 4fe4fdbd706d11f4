// The MIT backend against simulated actuators on the in-process bus (lock-step, virtual
// clock): lifecycle, joint mapping, reply-id slots, bus load, and each injected fault.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <memory>
#include <string>
#include <vector>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/bus_load.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::backends;
using mit::sim::Fault;
using mit::sim::FaultKind;

namespace {

constexpr std::int64_t kPeriod_ns = 10'000'000;

mit::sim::ActuatorParams params() {
  mit::sim::ActuatorParams p;
  p.inertia_kg_m2 = 0.004;
  p.viscous_nm_s_rad = 0.02;
  p.torque_limit_nm = 5;
  return p;
}

// Three joints: two share reply id 0 (two slots), one has its own.
LoopbackOptions three_joints() {
  LoopbackOptions o;
  const std::uint32_t reply[] = {0, 0, 0x20};
  for (std::uint32_t i = 0; i < 3; ++i) {
    mit::MitJointSpec j;
    j.name = "j" + std::to_string(i);
    j.can_id = i + 1;
    j.reply_id = reply[i];
    o.mit.joints.push_back(j);
    mit::sim::SimJoint s;
    s.name = j.name;
    s.can_id = j.can_id;
    s.reply_id = j.reply_id;
    s.params = params();
    s.initial_position_rad = 0.1 * (i + 1);
    o.sim_joints.push_back(s);
  }
  return o;
}

// A spy on the bus: every frame, in order.
struct Spy final : can::FrameListener {
  std::vector<can::Frame> frames;
  void on_frame(const can::RxFrame& f) noexcept override { frames.push_back(f.frame); }
};

}  // namespace

TEST_GROUP(MitBackend) {
  VirtualClock clock;
  std::unique_ptr<LoopbackBackend> be;
  JointState state;
  JointCommand cmd;

  void start(LoopbackOptions o) {
    be = std::make_unique<LoopbackBackend>(std::move(o), clock);
    Result<> r = be->configure();
    if (!r.ok()) FAIL(r.error().c_str());
  }
  void activate() {
    Result<> r = be->activate();
    if (!r.ok()) FAIL(r.error().c_str());
  }
  // One loop cycle: read, write, then time moves on.
  Status cycle() {
    const Status r = be->read(state);
    const Status w = be->write(cmd);
    clock.advance_ns(kPeriod_ns);
    return r == Status::fault || w == Status::fault ? Status::fault : r;
  }
  void hold_at(double q, double kp = 4.0, double kd = 0.2) {
    for (std::size_t i = 0; i < be->joint_count(); ++i) {
      cmd.position_rad[i] = q;
      cmd.kp[i] = kp;
      cmd.kd[i] = kd;
    }
  }
};

TEST(MitBackend, ActivatesReadsTheInitialStateAndTracksAPositionCommand) {
  start(three_joints());
  activate();
  CHECK(be->read(state) == Status::ok);
  for (int i = 0; i < 3; ++i) DOUBLES_EQUAL(0.1 * (i + 1), state.position_rad[i], 4e-4);
  hold_at(0.5);
  for (int k = 0; k < 300; ++k) CHECK(cycle() == Status::ok);
  for (int i = 0; i < 3; ++i) {
    // The law settles where kp·(p_des − p) + kd·v_des + t_ff = 0, with the values as the
    // actuator decoded them: 0 rad/s and 0 N·m do not encode exactly (half an LSB low), which
    // leaves a small offset the host's PID integrates away.
    const mit::sim::MitLaw& law = be->simulator().law(i);
    const double settled = law.p_des + (law.kd * law.v_des + law.t_ff) / law.kp;
    DOUBLES_EQUAL(settled, be->simulator().model(i).position_rad(), 1e-6);
    DOUBLES_EQUAL(0.5, settled, 3e-3);
    DOUBLES_EQUAL(be->simulator().model(i).position_rad(), state.position_rad[i],
                  mit::lsb(mit::MitRanges{}.position_rad, 16));
  }
  CHECK(be->deactivate().ok());
  for (int i = 0; i < 3; ++i) CHECK(!be->simulator().motor_mode(i));
}

TEST(MitBackend, MapsJointToActuatorByDirectionGearAndOffset) {
  LoopbackOptions o = three_joints();
  o.mit.joints[0].direction = -1;
  o.mit.joints[0].gear_ratio = 2;
  o.mit.joints[0].offset_rad = 0.5;
  start(o);
  activate();
  (void)be->read(state);
  // The actuator stands at 0.1 rad: joint = (0.1 - 0.5) / (-2) = 0.2.
  DOUBLES_EQUAL(0.2, state.position_rad[0], 4e-4);
  hold_at(0.3, 8.0, 0.4);
  for (int k = 0; k < 400; ++k) (void)cycle();
  // Joint 0.3 is actuator -2·0.3 + 0.5 = -0.1; joint gains are divided by gear².
  const mit::sim::MitLaw& law = be->simulator().law(0);
  DOUBLES_EQUAL(-0.1, law.p_des, mit::lsb(mit::MitRanges{}.position_rad, 16));
  DOUBLES_EQUAL(2.0, law.kp, mit::lsb(mit::MitRanges{}.kp, 12));
  DOUBLES_EQUAL(0.1, law.kd, mit::lsb(mit::MitRanges{}.kd, 12));
  const double settled = law.p_des + (law.kd * law.v_des + law.t_ff) / law.kp;
  DOUBLES_EQUAL(settled, be->simulator().model(0).position_rad(), 1e-6);
  DOUBLES_EQUAL((settled - 0.5) / -2.0, state.position_rad[0], 4e-4);
  // An effort of 1 N·m at the joint is −0.5 N·m at the actuator.
  cmd = JointCommand{};
  cmd.effort_nm[0] = 1.0;
  (void)cycle();
  DOUBLES_EQUAL(-0.5, be->simulator().law(0).t_ff, 0.01);
}

TEST(MitBackend, SlotOrderOnTheWireKeepsOneReplyPendingPerId) {
  // Built by hand on a bus we can spy on.
  VirtualClock c;
  can::InProcessBus bus(c);
  LoopbackOptions o = three_joints();
  mit::sim::ActuatorSimulator sim(o.sim_joints, 0.0005, c);
  const auto sim_filters = sim.command_filters();
  sim.connect(bus.attach(sim_filters, false, &sim));
  Spy spy;
  bus.attach({}, true, &spy);
  const can::Filter replies[] = {can::exact_standard_id(0), can::exact_standard_id(0x20)};
  mit::MitCanBackend mit("test", o.mit, bus.attach(replies, true), c, Pacing::lockstep);
  CHECK(mit.configure().ok());
  CHECK(mit.activate().ok());
  spy.frames.clear();
  JointCommand zero;
  CHECK(mit.write(zero) == Status::ok);
  // Wire order: slot 1 = j0 (reply 0) and j2 (reply 0x20), then slot 2 = j1 (reply 0).
  std::vector<std::string> seen;
  for (const can::Frame& f : spy.frames) seen.push_back(can::to_text(f).substr(0, 3));
  std::string got;
  for (const auto& x : seen) got += x + " ";
  STRCMP_EQUAL("001 000 003 020 002 000 ", got.c_str());
}

TEST(MitBackend, ReportsBusLoadPerCycle) {
  start(three_joints());
  activate();
  (void)cycle();
  (void)be->read(state);  // closes the cycle that the last write opened
  const can::BusLoadMeter& m = be->mit().bus_health().load;
  // 3 commands of 8 bytes + 3 replies of 8 bytes, each 111..135 bits.
  CHECK(m.last_bits() >= 6 * 111 && m.last_bits() <= 6 * 135);
  DOUBLES_EQUAL(m.last_bits() / 100.0, m.last_percent(), 1e-9);
}

TEST(MitBackend, ASilentJointDegradesThenFaultsAndIsNamed) {
  start(three_joints());
  activate();
  // Frame 1 was 'enter motor mode'; silent from its 3rd frame: 1 good command, then nothing.
  be->simulator().inject(Fault{FaultKind::silent, 2, {3, 0}, 0});
  CHECK(cycle() == Status::ok);
  CHECK(cycle() == Status::ok);        // read shows the reply to the last good command
  CHECK(cycle() == Status::degraded);  // 1 missed
  CHECK(cycle() == Status::fault);     // read: 2 missed; this write misses the 3rd
  CHECK(be->read(state) == Status::fault);
  CHECK(be->mit().fault() == mit::MitFault::silent_joint);
  LONGS_EQUAL(2, be->mit().fault_joint());
  STRCMP_EQUAL("j2 (CAN id 0x003): no reply for 3 cycles in a row",
               be->mit().describe_fault().c_str());
}

TEST(MitBackend, TheStateCarriesTheOldestStampAndMarksTheStaleJoint) {
  // One stale joint must not hide behind the fresh replies of the others: the state's stamp
  // is the stalest joint's, and its bit is set.
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::silent, 2, {3, 0}, 0});
  CHECK(cycle() == Status::ok);
  const std::int64_t last_good = clock.now_ns();
  CHECK(cycle() == Status::ok);
  LONGS_EQUAL(0, state.stale_joints);
  CHECK(static_cast<std::int64_t>(state.stamp_ns) >= last_good - kPeriod_ns);
  CHECK(cycle() == Status::degraded);
  LONGS_EQUAL(1u << 2, state.stale_joints);
  const std::uint64_t stale_stamp = state.stamp_ns;
  (void)cycle();
  // The others answered again; the stamp stays the silent joint's.
  LONGS_EQUAL(stale_stamp, state.stamp_ns);
  CHECK(static_cast<std::int64_t>(state.stamp_ns) < clock.now_ns() - 2 * kPeriod_ns);
}

TEST(MitBackend, GarbageRepliesAreCountedDroppedAndEndInAFault) {
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::garbage, 0, {0, 0}, 0});
  for (int k = 0; k < 4; ++k) (void)cycle();
  CHECK(be->read(state) == Status::fault);
  CHECK(be->mit().bus_health().parse_errors >= 3);
  CHECK(be->mit().fault() == mit::MitFault::silent_joint);
  LONGS_EQUAL(0, be->mit().fault_joint());
}

TEST(MitBackend, WrongIdRepliesAreUnexpectedAndTheJointGoesSilent) {
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::wrong_id, 1, {0, 0}, 0});
  for (int k = 0; k < 4; ++k) (void)cycle();
  CHECK(be->read(state) == Status::fault);
  CHECK(be->mit().bus_health().unexpected >= 3);
  LONGS_EQUAL(1, be->mit().fault_joint());
}

TEST(MitBackend, NanRepliesAreSaturatedCodesAndAFault) {
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::nan, 0, {3, 0}, 0});
  CHECK(cycle() == Status::ok);
  CHECK(cycle() == Status::fault);
  CHECK(be->mit().fault() == mit::MitFault::saturated_reply);
  LONGS_EQUAL(0, be->mit().fault_joint());
}

TEST(MitBackend, LateRepliesAreCountedAsLateNotUsed) {
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::late, 1, {0, 0}, 5'000'000});  // half a cycle late
  CHECK(cycle() == Status::ok);        // its first late reply: missed once
  CHECK(cycle() == Status::degraded);  // the late reply came in the next cycle: dropped
  CHECK(cycle() == Status::fault);     // three in a row
  CHECK(be->read(state) == Status::fault);
  CHECK(be->mit().joint_health(1).late >= 2);
  CHECK(be->mit().fault() == mit::MitFault::silent_joint);
}

TEST(MitBackend, AStuckEncoderShowsAsFrozenFeedbackWhileTheJointMoves) {
  start(three_joints());
  activate();
  be->simulator().inject(Fault{FaultKind::stuck_encoder, 0, {0, 0}, 0});
  cmd.effort_nm[0] = 0.05;
  CHECK(cycle() == Status::ok);
  const double frozen = state.position_rad[0];
  for (int k = 0; k < 50; ++k) CHECK(cycle() == Status::ok);
  DOUBLES_EQUAL(frozen, state.position_rad[0], 0);
  DOUBLES_EQUAL(0, state.velocity_rad_s[0], 0.04);
  CHECK(be->simulator().model(0).position_rad() > frozen + 0.2);
  // The backend cannot tell a stuck encoder from a joint held still; the supervisor's
  // tracking-error bound (rt/) is what trips on it.
}

TEST(MitBackend, BusOffIsAFaultAndTheRestartIsCounted) {
  start(three_joints());
  activate();
  be->simulator().inject(
      Fault{FaultKind::bus_off, -1, {7, 0}, 30'000'000});  // frames 1-3: activation
  CHECK(cycle() == Status::ok);
  CHECK(cycle() == Status::fault);
  CHECK(be->mit().fault() == mit::MitFault::bus_off);
  CHECK(be->mit().bus_health().bus_off);
  for (int k = 0; k < 5; ++k) (void)cycle();
  CHECK(be->mit().bus_health().restarts == 1);
  CHECK(!be->mit().bus_health().bus_off);
  CHECK(be->read(state) == Status::fault);  // faults latch until activate()
  CHECK(be->activate().ok());
  CHECK(be->read(state) == Status::ok);
}

TEST(MitBackend, NonFiniteCommandsAreNotSentAndFault) {
  start(three_joints());
  activate();
  const std::uint64_t commands = be->simulator().counters().commands;
  cmd.effort_nm[1] = std::nan("");
  CHECK(be->write(cmd) == Status::fault);
  LONGS_EQUAL(commands, be->simulator().counters().commands);
  CHECK(be->mit().fault() == mit::MitFault::non_finite_command);
  LONGS_EQUAL(1, be->mit().fault_joint());
}

TEST(MitBackend, ActivationNamesTheJointsThatDoNotAnswer) {
  LoopbackOptions o = three_joints();
  o.mit.activate_timeout_ns = 1'000'000;
  start(o);
  be->simulator().inject(Fault{FaultKind::silent, 1, {0, 0}, 0});
  const Result<> r = be->activate();
  CHECK(!r.ok());
  STRCMP_EQUAL(
      "loopback on inprocess: no reply to 'enter motor mode' within 1 ms from j1 (CAN id 0x002)",
      r.error().c_str());
}

TEST(MitBackend, ConfigureRefusesRepliesThatCannotBeToldApart) {
  LoopbackOptions o = three_joints();
  o.mit.joints[2].reply_id = 0;
  o.mit.joints[2].can_id = 0x101;  // byte 0 = 0x01, as joint 0's
  o.sim_joints[2].can_id = 0x101;
  be = std::make_unique<LoopbackBackend>(o, clock);
  const Result<> r = be->configure();
  CHECK(!r.ok());
  CHECK(r.error().find("could not be told from j0's") != std::string::npos);
}

TEST(MitBackend, TheShippedLoopbackConfigBuildsAndRuns) {
  config::Diagnostics d("loopback.yaml");
  auto cfg = hal::backends::load_setup(test::source("config/loopback.yaml"), d);
  if (!cfg) FAIL(d.format_all().c_str());
  auto backend = *make_backend(*cfg, clock);
  CHECK(backend != nullptr);
  CHECK(backend->pacing() == Pacing::lockstep);
  CHECK(backend->configure().ok());
  CHECK(backend->activate().ok());
  CHECK(backend->read(state) == Status::ok);
  DOUBLES_EQUAL(1.0, state.position_rad[0], 2e-3);  // sim.initial_rad
  DOUBLES_EQUAL(0.8, state.position_rad[3], 2e-3);
  DOUBLES_EQUAL(0.0, state.position_rad[4], 2e-3);  // RWristYaw starts at its hold_rad
  CHECK(backend->write(cmd) == Status::ok);
  // Bus load: 5 commands + 5 replies of 8 bytes a cycle, 111..135 bits each, at 1 Mbit/s and
  // 100 Hz (10,000 bits a cycle).
  for (int k = 0; k < 100; ++k) {
    (void)backend->read(state);
    (void)backend->write(cmd);
    clock.advance_ns(kPeriod_ns);
  }
  (void)backend->read(state);
  const can::BusLoadMeter& load = static_cast<LoopbackBackend&>(*backend).mit().bus_health().load;
  CHECK(load.mean_percent() >= 11.1 && load.max_percent() <= 13.5);
  // The same figures through the interface, as sketchd reports them.
  const BackendReport report = backend->report();
  CHECK(report.fault.empty());
  LONGS_EQUAL(2, report.lines.size());
  STRCMP_CONTAINS("bus: load mean ", report.lines[0].c_str());
  STRCMP_CONTAINS("of 1000 kbit/s", report.lines[0].c_str());
  STRCMP_EQUAL("simulator: 5 of 5 actuators still in motor mode", report.lines[1].c_str());
  bool has_replies = false;
  for (const auto& [key, value] : report.counters) {
    if (key == "RShoulderPitch.replies") has_replies = value >= 100;
  }
  CHECK(has_replies);
  CHECK(backend->deactivate().ok());
  // After deactivate, the simulator's side says every motor is off.
  const BackendReport after = backend->report();
  STRCMP_EQUAL("simulator: 0 of 5 actuators still in motor mode", after.lines[1].c_str());
  for (const auto& [key, value] : after.counters) {
    if (key.ends_with(".motor_on")) DOUBLES_EQUAL(0, value, 0);
  }
  backend->close();
}

TEST(MitBackend, TheFactoryBuildsTheNaoBackendsAndRefusesTheRealDcmOutsideNaoqi) {
  config::Diagnostics d("loopback.yaml");
  auto cfg = hal::backends::load_setup(test::source("config/nao-v5.yaml"), d);
  if (!cfg) FAIL(d.format_all().c_str());
  auto& nao = std::get<nao::NaoSettings>(cfg->backend);
  nao.link = nao::DcmLinkKind::fake;
  auto fake = make_backend(*cfg, clock);
  CHECK(fake.ok());
  STRCMP_EQUAL("dcm", std::string((*fake)->name()).c_str());
  nao.link = nao::DcmLinkKind::naoqi;
  const auto real = make_backend(*cfg, clock);
  CHECK(!real);
  CHECK(real.error().find("no NAOqi DCM in this process") != std::string::npos);
  nao.interface = nao::Interface::lola;
  auto lola = make_backend(*cfg, clock);
  CHECK(lola.ok());
  STRCMP_EQUAL("lola", std::string((*lola)->name()).c_str());
  CHECK_FALSE((*lola)->configure().ok());  // LoLA ticks in real time; this clock is virtual
}

TEST(MitBackend, TheLifecycleOutOfOrderIsRefusedNotACrash) {
  LoopbackOptions o = three_joints();
  be = std::make_unique<LoopbackBackend>(o, clock);
  CHECK(!be->activate().ok());
  CHECK(be->read(state) == Status::fault);
  CHECK(be->write(cmd) == Status::fault);
  CHECK(be->deactivate().ok());
  be->close();
  // A socketcan backend that could not open its interface behaves the same.
  config::Diagnostics d("can-arm.yaml");
  auto cfg = hal::backends::load_setup(test::source("config/can-arm.yaml"), d);
  std::get<SocketCanSetup>(cfg->backend).socketcan.interface = "sbnone0";
  auto sc = *make_backend(*cfg, clock);
  CHECK(!sc->configure().ok());
  CHECK(!sc->activate().ok());
  CHECK(sc->read(state) == Status::fault);
  CHECK(sc->write(cmd) == Status::fault);
}
