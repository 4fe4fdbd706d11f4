// The DCM fake's semantics (timed-command buffers, update types, interpolation, the wrapping
// int32 clock, the lag), and the DCM backend against it: aliases, what it sends each cycle,
// hardness only on change, ramps, faults, the watchdog, the threaded mode and zero allocations.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <thread>
#include <type_traits>

#include "hal/nao/test_arm.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/dcm_backend.hpp"
#include "sketchbot/hal/nao/mailbox.hpp"
#include "sketchbot/hal/nao/sim/dcm_fake.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::nao;

namespace {

const std::string kElbow = "RElbowRoll/Position/Actuator/Value";

struct Fixture {
  explicit Fixture(sim::DcmFakeOptions o = {}) : fake(std::move(o), clock) {
    auto a = fake.create_alias("one", {kElbow});
    CHECK(a.ok());
    alias = *a;
  }
  bool send(UpdateType u, std::initializer_list<std::int32_t> offsets,
            std::initializer_list<float> values) {
    std::vector<std::int32_t> t;
    for (std::int32_t o : offsets) t.push_back(fake.time_ms(o));
    std::vector<float> v(values);
    return fake.set_alias({alias, u, t.data(), t.size(), v.data(), 1});
  }
  float value() const { return fake.memory(kElbow); }
  VirtualClock clock;
  sim::DcmFake fake;
  int alias = -1;
};

}  // namespace

TEST_GROUP(DcmFake){};

TEST(DcmFake, TimeIsInt32MillisecondsThatWrap) {
  sim::DcmFakeOptions o;
  o.start_time_ms = std::numeric_limits<std::int32_t>::max() - 25;
  Fixture f(o);
  const std::int32_t t0 = f.fake.time_ms(0);
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::max() - 25, t0);
  for (int i = 0; i < 5; ++i) f.fake.step();
  const std::int32_t t1 = f.fake.time_ms(0);
  CHECK(t1 < 0);  // wrapped
  LONGS_EQUAL(50, dcm_time_diff(t1, t0));
  LONGS_EQUAL(-50, dcm_time_diff(t0, t1));
  LONGS_EQUAL(std::numeric_limits<std::int32_t>::min() + 24, t1);
  LONGS_EQUAL(t1 + 7, f.fake.time_ms(7));
}

TEST(DcmFake, InterpolatesLinearlyTowardsAFutureCommandThenHolds) {
  Fixture f;
  // 0.8 now (RElbowRoll starts at 0.8 in the seated pose); 1.3 in 100 ms.
  CHECK(f.send(UpdateType::clear_all, {100}, {1.3f}));
  for (int i = 1; i <= 10; ++i) {
    f.fake.step();
    DOUBLES_EQUAL(0.8 + 0.05 * i, f.value(), 1e-5);
  }
  f.fake.step();
  DOUBLES_EQUAL(1.3, f.value(), 1e-6);  // no command left: the last value holds
  LONGS_EQUAL(0, f.fake.buffered(kElbow));
}

TEST(DcmFake, PastStampedCommandsApplyOnTheNextTick) {
  Fixture f;
  f.fake.step();
  CHECK(f.send(UpdateType::clear_all, {-30}, {0.5f}));
  DOUBLES_EQUAL(0.8, f.value(), 1e-6);  // not before the next cycle
  f.fake.step();
  DOUBLES_EQUAL(0.5, f.value(), 1e-6);  // at once, no interpolation
}

TEST(DcmFake, UpdateTypes) {
  Fixture f;
  CHECK(f.send(UpdateType::merge, {100, 200, 300}, {1.0f, 1.1f, 1.2f}));
  LONGS_EQUAL(3, f.fake.buffered(kElbow));
  CHECK(f.send(UpdateType::merge, {150}, {1.05f}));
  LONGS_EQUAL(4, f.fake.buffered(kElbow));
  // ClearAfter: commands later than the earliest new one (250) go: 300.
  CHECK(f.send(UpdateType::clear_after, {250}, {1.15f}));
  LONGS_EQUAL(4, f.fake.buffered(kElbow));  // 100 150 200 250
  // ClearBefore: commands earlier than the latest new one (220) go: 100 150 200.
  CHECK(f.send(UpdateType::clear_before, {210, 220}, {1.1f, 1.12f}));
  LONGS_EQUAL(3, f.fake.buffered(kElbow));  // 210 220 250
  CHECK(f.send(UpdateType::clear_all, {50}, {0.9f}));
  LONGS_EQUAL(1, f.fake.buffered(kElbow));
  // ClearAll with its one command in the past: applied next cycle, buffer empty.
  CHECK(f.send(UpdateType::clear_all, {-5}, {0.7f}));
  f.fake.step();
  DOUBLES_EQUAL(0.7, f.value(), 1e-6);
  LONGS_EQUAL(0, f.fake.buffered(kElbow));
}

TEST(DcmFake, InterpolationAcrossTheWrap) {
  sim::DcmFakeOptions o;
  o.start_time_ms = std::numeric_limits<std::int32_t>::max() - 45;
  Fixture f(o);
  CHECK(f.send(UpdateType::clear_all, {100}, {1.3f}));  // stamped after the wrap
  CHECK(f.fake.time_ms(100) < 0);
  for (int i = 1; i <= 10; ++i) {
    f.fake.step();
    DOUBLES_EQUAL(0.8 + 0.05 * i, f.value(), 1e-5);
  }
}

TEST(DcmFake, MalformedCommandsAndUnknownKeysAreRefused) {
  Fixture f;
  std::int32_t t = f.fake.time_ms(0);
  float v[2] = {1, 2};
  CHECK_FALSE(f.fake.set_alias({f.alias, UpdateType::clear_all, &t, 1, v, 2}));  // 2 values, 1 key
  CHECK_FALSE(f.fake.set_alias({7, UpdateType::clear_all, &t, 1, v, 1}));
  float nan = std::numeric_limits<float>::quiet_NaN();
  CHECK_FALSE(f.fake.set_alias({f.alias, UpdateType::clear_all, &t, 1, &nan, 1}));
  const auto a = f.fake.create_alias("bad", {"RElbowRoll/Position/Actuator/Value", "Nope/Value"});
  CHECK_FALSE(a.ok());
  CHECK(a.error().find("Nope/Value") != std::string::npos);
  CHECK_FALSE(f.fake.sensor_pointers({"RElbowRoll/Nothing"}).ok());
  // The long key form is the same actuator.
  CHECK(f.fake.create_alias("long", {"Device/SubDeviceList/RElbowRoll/Position/Actuator/Value"})
            .ok());
}

TEST(DcmFake, BufferHolds512CommandsPerActuator) {
  Fixture f;
  for (int i = 0; i < 600; ++i) CHECK(f.send(UpdateType::merge, {10 + i}, {1.0f}));
  LONGS_EQUAL(512, f.fake.buffered(kElbow));
  LONGS_EQUAL(88, f.fake.overflows());
}

TEST(DcmFake, TheSensorLagsTheActuator) {
  sim::DcmFakeOptions o;
  o.plant.delay_ticks = 2;
  o.plant.time_constant_s = 0.02;
  o.plant.arm.enabled = false;  // the simple servo: this is about the delay, not the body
  Fixture f(o);
  auto h = f.fake.create_alias("h", {"RElbowRoll/Hardness/Actuator/Value"});
  std::int32_t t = f.fake.time_ms(0);
  float one = 1.0f;
  CHECK(f.fake.set_alias({*h, UpdateType::clear_all, &t, 1, &one, 1}));
  CHECK(f.send(UpdateType::clear_all, {0}, {1.2f}));
  const std::string sensor = "RElbowRoll/Position/Sensor/Value";
  f.fake.step();
  DOUBLES_EQUAL(1.2, f.value(), 1e-6);               // the actuator value at once
  DOUBLES_EQUAL(0.8, f.fake.memory(sensor), 0.002);  // the joint not yet
  f.fake.step();
  DOUBLES_EQUAL(0.8, f.fake.memory(sensor), 0.002);
  f.fake.step();
  CHECK(f.fake.memory(sensor) > 0.85f);  // moving after the two-tick delay
  for (int i = 0; i < 30; ++i) f.fake.step();
  DOUBLES_EQUAL(1.2, f.fake.memory(sensor), 0.002);
}

TEST_GROUP(Mailbox){};

TEST(Mailbox, TheReaderGetsTheNewestCompleteValue) {
  Mailbox<int> m;
  CHECK_FALSE(m.take());
  m.back() = 1;
  m.publish();
  m.back() = 2;
  m.publish();
  CHECK(m.take());
  LONGS_EQUAL(2, m.front());
  CHECK_FALSE(m.take());
  LONGS_EQUAL(2, m.front());
}

TEST(Mailbox, ConcurrentWriterAndReaderSeeWholeValues) {
  struct V {
    std::uint64_t a = 0, b = 0;
  };
  Mailbox<V> m;
  std::atomic<bool> done{false};
  std::thread w([&] {
    for (std::uint64_t i = 1; i <= 200000; ++i) {
      m.back() = V{i, ~i};
      m.publish();
    }
    done.store(true);
  });
  std::uint64_t last = 0;
  bool torn = false, backwards = false;
  while (!done.load()) {
    if (m.take()) {
      const V& v = m.front();
      torn = torn || v.b != ~v.a;
      backwards = backwards || v.a < last;
      last = v.a;
    }
  }
  w.join();
  CHECK_FALSE(torn);
  CHECK_FALSE(backwards);
}

// ---- the DCM backend ----

namespace {

DcmOptions dcm_options() {
  DcmOptions o;
  o.arm = test::nao_test_arm(0.1);  // 10-cycle ramps
  o.missed_cycles_fault = 3;
  return o;
}

// On the real clock the backend's cycle (this thread) and the DCM fake's thread run as on the
// robot where the test is root: SCHED_FIFO 50 and 60 (the rig's test::FifoScope), so other work
// on the machine does not delay them, and the production bound stands on both clocks: 3 missed
// cycles in a row are a fault. Measured with tests/load/run-under-load.sh (two CPU hogs):
// docs/reliability.md.

Status tick(Backend& b, JointState& s, double elbow) {
  const Status r = b.read(s);
  if (r == Status::fault) return r;
  JointCommand c{};
  for (std::size_t j = 0; j < 5; ++j) {
    c.position_rad[j] = s.position_rad[j];
    c.stiffness[j] = 0.8;
  }
  c.position_rad[3] = elbow;
  return worst(r, b.write(c));
}

const int kElbowIndex = joint_index("RElbowRoll");

// A DCM fake on clock C and the backend on it, configured and activated.
template <class C>
struct Rig {
  explicit Rig(sim::DcmFakeOptions o = {}, bool record = false, DcmOptions options = dcm_options())
      : fake(std::move(o), clock), b(std::move(options), fake, clock) {
    fake.record_sends(record);
    std::optional<test::FifoScope> fake_priority;
    if (std::is_same_v<C, MonotonicClock>) fake_priority.emplace(60);
    CHECK(b.configure().ok());
    CHECK(b.activate().ok());
  }
  // On the real clock the backend's cycle here runs at 50, the fake's thread at 60: it starts
  // when the backend connects its hooks, and inherits the scheduling of the thread that does.
  std::optional<test::FifoScope> loop_priority =
      std::is_same_v<C, MonotonicClock> ? std::optional<test::FifoScope>(std::in_place, 50)
                                        : std::nullopt;
  C clock;
  sim::DcmFake fake;
  DcmBackend b;
  JointState s;
};

}  // namespace

TEST_GROUP(DcmBackend){};

TEST(DcmBackend, SendsOneTimedPositionCommandPerCycleAndHardnessOnlyOnChange) {
  Rig<VirtualClock> rig({}, true);
  sim::DcmFake& fake = rig.fake;
  DcmBackend& b = rig.b;
  JointState& s = rig.s;
  for (int i = 0; i < 20; ++i) LONGS_EQUAL(0, static_cast<int>(tick(b, s, 1.0)));
  const auto sends = fake.sends();
  // Activate: 10 ramp cycles, each a position and a hardness command (the hardness changes);
  // the first loop cycles' hardness equals the ramp's end: position commands only.
  int position = 0, hardness = 0;
  for (const auto& c : sends) {
    LONGS_EQUAL(static_cast<int>(UpdateType::clear_all), static_cast<int>(c.update));
    LONGS_EQUAL(1, c.times.size());
    LONGS_EQUAL(kJointCount, c.values.size());
    (c.alias == 0 ? position : hardness)++;
  }
  // The loop's 20th command goes out in the next cycle's preProcess: 19 so far.
  LONGS_EQUAL(10 + 19, position);
  LONGS_EQUAL(10, hardness);
  // The stamp is the DCM time of the cycle that sent it ("0 delay").
  const auto& last = sends.back();
  LONGS_EQUAL(fake.time_ms(0), last.times[0]);
  DOUBLES_EQUAL(1.0, last.values[static_cast<std::size_t>(kElbowIndex)], 1e-6);
  // Other joints: limp at their measured position.
  DOUBLES_EQUAL(0.0, fake.memory("HeadYaw/Hardness/Actuator/Value"), 0);
  DOUBLES_EQUAL(0.8, fake.memory("RElbowRoll/Hardness/Actuator/Value"), 1e-6);
  DOUBLES_EQUAL(1.0, s.position_rad[3], 0.01);
  CHECK(b.deactivate().ok());
  DOUBLES_EQUAL(0.0, fake.memory("RElbowRoll/Hardness/Actuator/Value"), 0);
  // The ramp down went through every step, not straight to 0.
  int down = 0;
  for (const auto& c : fake.sends()) {
    if (c.alias == 1) {
      const float h = c.values[static_cast<std::size_t>(kElbowIndex)];
      if (h > 0.01f && h < 0.79f) ++down;
    }
  }
  CHECK(down >= 2 * 8);  // up and down, 10 steps each
}

TEST(DcmBackend, TemperatureStatusThreeIsAFault) {
  sim::DcmFakeOptions o;
  o.temperature_joint = joint_index("RShoulderPitch");
  o.temperature_status = 3;
  o.temperature_from_cycle = 30;
  Rig<VirtualClock> rig(o);
  sim::DcmFake& fake = rig.fake;
  DcmBackend& b = rig.b;
  JointState& s = rig.s;
  Status r = Status::ok;
  for (int i = 0; i < 40 && r != Status::fault; ++i) r = tick(b, s, 1.0);
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(r));
  CHECK(b.report().fault.find("RShoulderPitch reached status 3") != std::string::npos);
  CHECK(b.deactivate().ok());
  DOUBLES_EQUAL(0.0, fake.memory("RElbowRoll/Hardness/Actuator/Value"), 0);
}

TEST(DcmBackend, AFrozenDcmIsMissedCyclesThenAFault) {
  sim::DcmFakeOptions o;
  o.freeze_from_cycle = 25;
  Rig<VirtualClock> rig(o);
  DcmBackend& b = rig.b;
  JointState& s = rig.s;
  int degraded = 0;
  Status r = Status::ok;
  for (int i = 0; i < 40 && r != Status::fault; ++i) {
    r = tick(b, s, 1.0);
    if (r == Status::degraded) ++degraded;
  }
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(r));
  LONGS_EQUAL(2, degraded);
  CHECK(b.report().fault.find("without sensors") != std::string::npos);
  const auto d = b.deactivate();
  CHECK_FALSE(d.ok());  // a frozen DCM cannot take the ramp down: said, not hidden
}

TEST(DcmBackend, AMissedCycleGivesTheLastMeasurementNotTheCallersState) {
  sim::DcmFakeOptions o;
  o.freeze_from_cycle = 11;  // the first cycle and the 10-cycle ramp ran
  Rig<VirtualClock> rig(o);
  JointState fresh{};
  LONGS_EQUAL(static_cast<int>(Status::degraded), static_cast<int>(rig.b.read(fresh)));
  DOUBLES_EQUAL(1.0, fresh.position_rad[0], 0.01);
  DOUBLES_EQUAL(0.8, fresh.position_rad[3], 0.01);
}

TEST(DcmBackend, ALoopThatStopsWritingIsSetDownByPreProcessThroughTheDcm) {
  Rig<VirtualClock> rig;
  sim::DcmFake& fake = rig.fake;
  DcmBackend& b = rig.b;
  JointState& s = rig.s;
  for (int i = 0; i < 5; ++i) (void)tick(b, s, 1.0);
  // The loop stops: nobody calls read() or write(); the DCM keeps cycling. After
  // missed_cycles_fault cycles preProcess sends one timed hardness command, 0.4 (from 0.8)
  // falling to 0 over ramp_down_s (0.1 s here), and the DCM carries it out with nobody else
  // in the loop.
  const std::string hardness = "RElbowRoll/Hardness/Actuator/Value";
  for (int i = 0; i < 5; ++i) fake.step();
  const float first = fake.memory(hardness);
  CHECK(first > 0.3f);
  CHECK(first <= 0.4f);
  for (int i = 0; i < 5; ++i) fake.step();  // half of it
  DOUBLES_EQUAL(0.2, fake.memory(hardness), 0.05);
  for (int i = 0; i < 6; ++i) fake.step();
  DOUBLES_EQUAL(0.0, fake.memory(hardness), 0);
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(b.read(s)));
  CHECK(b.report().fault.find("preProcess set the body down") != std::string::npos);
  CHECK(b.deactivate().ok());
}

TEST(DcmBackend, ThreadedOnTheRealClock) {
  Rig<MonotonicClock> rig;
  sim::DcmFake& fake = rig.fake;
  DcmBackend& b = rig.b;
  JointState& s = rig.s;
  Status worst_status = Status::ok;
  for (int i = 0; i < 50; ++i) worst_status = worst(worst_status, tick(b, s, 1.1));
  CHECK_TEXT(worst_status != Status::fault, b.report().fault.c_str());
  DOUBLES_EQUAL(1.1, s.position_rad[3], 0.01);
  CHECK(b.deactivate().ok());
  DOUBLES_EQUAL(0.0, fake.memory("RElbowRoll/Hardness/Actuator/Value"), 0);
}

namespace {
template <class C>
std::size_t allocations(int ticks) {
  Rig<C> r;
  std::size_t n = 0;
  {
    test::AllocationCounter count;  // on the real clock the DCM thread's cycles count too
    for (int i = 0; i < ticks; ++i) (void)tick(r.b, r.s, 0.5 + 0.0002 * i);
    n = count.count();
  }
  CHECK(r.b.deactivate().ok());
  return n;
}
}  // namespace

TEST(DcmBackend, NoAllocationPerTickSteppedOrThreaded) {
  LONGS_EQUAL(0, allocations<VirtualClock>(3000));
  LONGS_EQUAL(0, allocations<MonotonicClock>(100));
}

TEST(DcmBackend, VirtualClockNeedsASteppedLink) {
  MonotonicClock real;
  sim::DcmFake threaded({}, real);
  VirtualClock clock;
  DcmBackend b(dcm_options(), threaded, clock);
  CHECK_FALSE(b.configure().ok());
}
