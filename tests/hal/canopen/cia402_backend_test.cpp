// The CiA 402 backend against simulated drives on the in-process bus, through the set-up of
// config/cia402-loopback.yaml: configure() leaves the drives mapped as asked (read from the
// drives themselves), activate() and deactivate() walk the state machine, the cycle moves the
// joints and allocates nothing, and each fault ends where docs/can.md says.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <string>
#include <tuple>

#include "sketchbot/hal/backends/cia402_arm.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::backends;
using sketchbot::hal::canopen::DriveState;

namespace {

Cia402ArmOptions shipped() {
  config::Diagnostics d("cia402-loopback.yaml");
  auto s = load_setup(test::source("config/cia402-loopback.yaml"), d);
  if (!s) FAIL(d.format_all().c_str());
  const Cia402ArmOptions* c = cia402_options(*s);
  CHECK(c != nullptr);
  return *c;
}

struct Arm {
  VirtualClock clock;
  Cia402Arm arm;
  JointState state;
  JointCommand cmd;
  explicit Arm(Cia402ArmOptions o) : arm(std::move(o), clock) {}
  void up() {
    Result<> r = arm.configure();
    CHECK_TEXT(r.ok(), r.error().c_str());
    r = arm.activate();
    CHECK_TEXT(r.ok(), r.error().c_str());
    CHECK(arm.read(state) != Status::fault);
    for (std::size_t i = 0; i < arm.joint_count(); ++i) cmd.position_rad[i] = state.position_rad[i];
  }
  Status cycle() {
    clock.advance_ns(10'000'000);
    const Status r = arm.read(state);
    const Status w = arm.write(cmd);
    return worst(r, w);
  }
};

}  // namespace

TEST_GROUP(Cia402Backend){};

TEST(Cia402Backend, ConfigureMapsThePdosAndWritesTheLimitsToTheDrive) {
  Arm a(shipped());
  a.up();
  canopen::sim::DriveSimulator& sim = a.arm.simulator();
  for (std::size_t i = 0; i < 3; ++i) {
    std::uint32_t v = 0;
    auto obj = [&](std::uint16_t index, std::uint8_t sub) {
      CHECK(sim.object(i, {index, sub}, v));
      return v;
    };
    LONGS_EQUAL(8, obj(0x6060, 0));
    LONGS_EQUAL(2, obj(0x1600, 0));
    LONGS_EQUAL(0x60400010, obj(0x1600, 1));
    LONGS_EQUAL(0x607A0020, obj(0x1600, 2));
    LONGS_EQUAL(0x60410010, obj(0x1A00, 1));
    LONGS_EQUAL(0x60640020, obj(0x1A00, 2));
    LONGS_EQUAL(0x606C0020, obj(0x1A01, 1));
    LONGS_EQUAL(0x60770010, obj(0x1A01, 2));
    LONGS_EQUAL(1, obj(0x1800, 2));
    CHECK((obj(0x1802, 1) & canopen::kPdoInvalid) != 0);  // the drive's own TPDO3: off
    CHECK((obj(0x1401, 1) & canopen::kPdoInvalid) != 0);  // no offsets unless asked for
    LONGS_EQUAL(0x007F0032, obj(0x1016, 1));  // the host (127) at 50 ms, from activate()
    LONGS_EQUAL(50, obj(0x1017, 0));
    LONGS_EQUAL(3, obj(0x6007, 0));
    LONGS_EQUAL(2, obj(0x605A, 0));
    LONGS_EQUAL(std::lround(0.1 * 10430.378), obj(0x6065, 0));
    LONGS_EQUAL(20, obj(0x6066, 0));
    CHECK(sim.state(i) == DriveState::operation_enabled);
    CHECK(a.arm.drives().device_names()[i].find("CiA 402") != std::string::npos);
  }
  // Software limits from the joints' limits: base_yaw ±1.5 rad.
  std::uint32_t lo = 0, hi = 0;
  CHECK(sim.object(0, {0x607D, 1}, lo));
  CHECK(sim.object(0, {0x607D, 2}, hi));
  LONGS_EQUAL(-15646, static_cast<std::int32_t>(lo));
  LONGS_EQUAL(15646, static_cast<std::int32_t>(hi));
  CHECK(a.arm.deactivate().ok());
  for (std::size_t i = 0; i < 3; ++i) {
    CHECK(sim.state(i) == DriveState::switch_on_disabled);
    CHECK(sim.nmt(i) == canopen::NmtState::pre_operational);
    std::uint32_t consumer = 1;
    CHECK(sim.object(i, {0x1016, 1}, consumer));
    LONGS_EQUAL(0, consumer);  // no longer watching the host
  }
}

TEST(Cia402Backend, TheJointsFollowAndTheCycleAllocatesNothing) {
  Arm a(shipped());
  a.up();
  const double q0 = a.state.position_rad[2];
  int ok = 0;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 5000; ++k) {
      a.cmd.position_rad[2] = q0 + 0.3 * std::sin(k * 2e-3);
      ok += a.cycle() == Status::ok ? 1 : 0;
    }
    LONGS_EQUAL(0, counter.count());
  }
  LONGS_EQUAL(5000, ok);
  // The drive's servo is one cycle behind the target: within 0.02 rad of it.
  DOUBLES_EQUAL(a.cmd.position_rad[2], a.state.position_rad[2], 0.02);
  CHECK(a.arm.deactivate().ok());
}

TEST(Cia402Backend, ADriveInFaultIsResetOnlyWhenTheSetUpSaysSoAndALateBootIsMet) {
  Cia402ArmOptions o = shipped();
  o.drives.fault_reset = canopen::FaultReset::on_activate;
  o.faults = {{canopen::sim::FaultKind::boot_in_fault, 1, {0, 0}, 0x2310, 0},
              {canopen::sim::FaultKind::late_boot, 2, {0, 0}, 0, 700'000'000}};
  Arm a(std::move(o));
  a.up();  // fault reset for the one, a 0.7 s wait for the other
  CHECK(a.arm.simulator().state(1) == DriveState::operation_enabled);
  CHECK(a.clock.now_ns() >= 700'000'000);
  CHECK(a.arm.deactivate().ok());
}

TEST(Cia402Backend, ByDefaultADriveInFaultIsRefusedNamingItsErrorCode) {
  // Before, activate() reset every fault it met by itself.
  Cia402ArmOptions o = shipped();
  CHECK(o.drives.fault_reset == canopen::FaultReset::never);
  o.faults = {{canopen::sim::FaultKind::boot_in_fault, 1, {0, 0}, 0x2310, 0}};
  Arm a(std::move(o));
  CHECK(a.arm.configure().ok());
  const Result<> r = a.arm.activate();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS(
      "shoulder (node 2) is in Fault (error code 0x603F: continuous over-current (0x2310)): not "
      "reset (backend.fault_reset: never)",
      r.error().c_str());
  CHECK(a.arm.simulator().state(1) == DriveState::fault);  // activate() left it as it was
  CHECK(a.arm.simulator().state(0) != DriveState::operation_enabled);
  (void)a.arm.deactivate();
}

TEST(Cia402Backend, ADriveWhoseFaultComesBackIsNotResetInALoop) {
  Cia402ArmOptions o = shipped();
  o.drives.fault_reset = canopen::FaultReset::on_activate;
  o.faults = {{canopen::sim::FaultKind::fault_persists, 2, {0, 0}, 0x4310, 0}};
  Arm a(std::move(o));
  CHECK(a.arm.configure().ok());
  const std::uint64_t emcy_before = a.arm.simulator().record(2).emcy_sent;
  const Result<> r = a.arm.activate();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS(
      "elbow (node 3) is in Fault (error code 0x603F: excess temperature of the drive "
      "(0x4310)): still in Fault 100 ms after its fault reset: not reset again",
      r.error().c_str());
  // Reset edges come at most every other cycle for 100 ms: a handful, then it gives up.
  CHECK(a.arm.simulator().record(2).emcy_sent - emcy_before <= 6);
  CHECK(a.clock.now_ns() < 500'000'000);
  (void)a.arm.deactivate();
}

TEST(Cia402Backend, TorqueModeRefusesARatedTorqueOfZero) {
  // CST commands in per mille of 0x6076: with 0 every torque would silently be 0.
  Cia402ArmOptions o = shipped();
  o.drives.mode = canopen::Cia402Mode::cst;
  o.sim_drives[1].rated_torque_nm = 0;
  Arm a(std::move(o));
  const Result<> r = a.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("shoulder (node 2): object 0x6076 (motor rated torque) is 0", r.error().c_str());
}

TEST(Cia402Backend, ADriveLackingAnObjectItCanDoWithoutIsDrivenWithAWarning) {
  // No interpolation period (it follows SYNC), no software limits, no abort-connection code:
  // before, the start-up ended on the first with an SDO abort.
  Cia402ArmOptions o = shipped();
  o.sim_drives[0].absent_objects = {0x60C2, 0x607D, 0x6007};
  Arm a(std::move(o));
  a.up();
  const BackendReport rep = a.arm.report();
  std::string all;
  for (const std::string& w : rep.warnings) all += w + "\n";
  STRCMP_CONTAINS("base_yaw (node 1): lacks object 0x60C2:01 (interpolation period, value)",
                  all.c_str());
  STRCMP_CONTAINS("lacks object 0x607D:01 (software position limit, min)", all.c_str());
  STRCMP_CONTAINS("lacks object 0x6007:00 (abort connection option code)", all.c_str());
  LONGS_EQUAL(5, rep.warnings.size());
  for (int k = 0; k < 50; ++k) CHECK(a.cycle() == Status::ok);
  CHECK(a.arm.deactivate().ok());
  // What the safety needs is refused, named.
  for (const auto& [index, says] :
       {std::pair<std::uint16_t, const char*>{0x1016, "lacks object 0x1016:01"},
        std::pair<std::uint16_t, const char*>{0x6065, "lacks object 0x6065:00"}}) {
    Cia402ArmOptions t = shipped();
    t.sim_drives[2].absent_objects = {index};
    Arm b(std::move(t));
    const Result<> r = b.arm.configure();
    CHECK_FALSE(r.ok());
    STRCMP_CONTAINS(says, r.error().c_str());
    STRCMP_CONTAINS("which the safety or the mode needs: not driven", r.error().c_str());
  }
}

TEST(Cia402Backend, AWindowOrSpeedBeyondTheDrivesUnsignedRangeIsRefusedNotWrapped) {
  // Before, 1e6 rad of following error became 0x6065 = 1.04e10 counts, cut to 32 bits.
  Cia402ArmOptions o = shipped();
  o.drives.joints[1].following_error_rad = 1e6;
  Arm a(std::move(o));
  Result<> r = a.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("0x6065 (following error window) would be", r.error().c_str());
  STRCMP_CONTAINS("outside 1..2^32-1", r.error().c_str());
  Cia402ArmOptions t = shipped();
  t.drives.joints[2].max_speed_rad_s = 0;
  Arm b(std::move(t));
  r = b.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("0x607F (max profile velocity) would be 0", r.error().c_str());
}

TEST(Cia402Backend, TheInterpolationPeriodIsWrittenWithItsExponent) {
  // 10 ms is 10 × 10^-3; 2.5 ms is 25 × 10^-4 (before: rounded to 2 or 3 whole ms).
  for (const auto& [period, value, index] :
       {std::tuple{0.01, 10u, -3}, std::tuple{0.0025, 25u, -4}, std::tuple{0.004, 4u, -3}}) {
    Cia402ArmOptions o = shipped();
    o.drives.period_s = period;
    Arm a(std::move(o));
    const Result<> r = a.arm.configure();
    CHECK_TEXT(r.ok(), r.error().c_str());
    std::uint32_t v = 0, e = 0;
    CHECK(a.arm.simulator().object(0, {0x60C2, 1}, v));
    CHECK(a.arm.simulator().object(0, {0x60C2, 2}, e));
    LONGS_EQUAL(value, v);
    LONGS_EQUAL(index, static_cast<std::int8_t>(e));
  }
}

TEST(Cia402Backend, ADriveThatNeverBootsIsNamed) {
  Cia402ArmOptions o = shipped();
  o.drives.boot_timeout_ns = 200'000'000;
  o.faults = {{canopen::sim::FaultKind::late_boot, 1, {0, 0}, 0, 5'000'000'000}};
  Arm a(std::move(o));
  Result<> r = a.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS(
      "no boot-up (heartbeat 0x00) within 200 ms of NMT reset communication from "
      "shoulder (node 2)",
      r.error().c_str());
}

TEST(Cia402Backend, AnEmergencyIsAFaultNamingTheJointAndTheCode) {
  Cia402ArmOptions o = shipped();
  Arm a(std::move(o));
  a.up();
  a.arm.simulator().inject({canopen::sim::FaultKind::emcy, 0, {0, 0}, 0x4310, 0});
  Status s = Status::ok;
  for (int k = 0; k < 5 && s != Status::fault; ++k) s = a.cycle();
  CHECK(s == Status::fault);
  STRCMP_EQUAL("base_yaw (node 1): EMCY excess temperature of the drive (0x4310)",
               a.arm.drives().describe_fault().c_str());
  CHECK(a.arm.deactivate().ok());  // the faulted drive is reset to Switch on disabled
}

TEST(Cia402Backend, ABlockedJointTripsTheDrivesFollowingError) {
  Arm a(shipped());
  a.up();
  a.arm.simulator().inject({canopen::sim::FaultKind::blocked, 2, {0, 0}, 0, 0});
  const double q0 = a.state.position_rad[2];
  Status s = Status::ok;
  int k = 0;
  for (; k < 200 && s != Status::fault; ++k) {
    a.cmd.position_rad[2] = q0 + 0.01 * k;  // 1 rad/s: 0.1 rad of error after 100 ms
    s = a.cycle();
  }
  CHECK(s == Status::fault);
  CHECK(k > 9 && k < 20);
  STRCMP_CONTAINS("elbow (node 3): EMCY following error (0x8611)",
                  a.arm.drives().describe_fault().c_str());
  CHECK(a.arm.deactivate().ok());
}

TEST(Cia402Backend, ASilentDriveFaultsTheOthersStopAndItStopsItself) {
  Arm a(shipped());
  a.up();
  a.arm.simulator().inject({canopen::sim::FaultKind::silent, 1, {0, 0}, 0, 0});
  Status s = Status::ok;
  int k = 0;
  for (; k < 20 && s != Status::fault; ++k) s = a.cycle();
  CHECK(s == Status::fault);
  LONGS_EQUAL(5, k);  // silent_cycles
  STRCMP_CONTAINS("shoulder (node 2): no TPDO for 5 cycles",
                  a.arm.drives().describe_fault().c_str());
  const std::int64_t stop_at = a.clock.now_ns();
  Result<> r = a.arm.deactivate();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("not confirmed in Switch on disabled: shoulder (node 2); each guards itself",
                  r.error().c_str());
  canopen::sim::DriveSimulator& sim = a.arm.simulator();
  CHECK(sim.state(0) == DriveState::switch_on_disabled);
  CHECK(sim.state(2) == DriveState::switch_on_disabled);
  // The silent one heard nothing since the fault began: its own heartbeat consumer stops it
  // within its 50 ms of the last heartbeat it heard, plus one cycle (the host's steps here).
  a.clock.advance_ns(100'000'000);
  sim.poll();
  const auto& rec = sim.record(1);
  CHECK(sim.state(1) != DriveState::operation_enabled);
  STRCMP_EQUAL("heartbeat loss", rec.left_because);
  CHECK(rec.left_enabled_at_ns - rec.last_host_heartbeat_ns <= 60'000'000);
  CHECK(rec.left_enabled_at_ns < stop_at + 60'000'000);
}

TEST(Cia402Backend, WhenTheHostStopsEveryDriveLeavesOperationEnabledWithinTheTimeout) {
  Arm a(shipped());
  a.up();
  for (int k = 0; k < 50; ++k) CHECK(a.cycle() == Status::ok);
  // The host dies: no more frames. Time goes on; the drives run their timers.
  canopen::sim::DriveSimulator& sim = a.arm.simulator();
  for (int ms = 0; ms < 100; ++ms) {
    a.clock.advance_ns(1'000'000);
    sim.poll();
  }
  const std::int64_t period = 10'000'000, timeout = 50'000'000;
  for (std::size_t i = 0; i < 3; ++i) {
    const auto& rec = sim.record(i);
    CHECK(sim.state(i) != DriveState::operation_enabled);
    STRCMP_EQUAL("heartbeat loss", rec.left_because);
    CHECK(rec.left_enabled_at_ns - rec.last_host_heartbeat_ns <= timeout + period);
  }
}

TEST(Cia402Backend, TorqueModeRunsTheImpedanceLawOnTheHost) {
  Cia402ArmOptions o = shipped();
  o.drives.mode = canopen::Cia402Mode::cst;
  Arm a(std::move(o));
  CHECK(a.arm.command_interface() == CommandInterface::effort);
  a.up();
  std::uint32_t mode = 0;
  CHECK(a.arm.simulator().object(0, {0x6060, 0}, mode));
  LONGS_EQUAL(10, mode);
  std::uint32_t map = 0;
  CHECK(a.arm.simulator().object(0, {0x1600, 2}, map));
  LONGS_EQUAL(0x60710010, map);
  const double target = a.state.position_rad[0] + 0.2;
  for (std::size_t i = 0; i < 3; ++i) {
    a.cmd.kp[i] = 100;
    a.cmd.kd[i] = 4;
  }
  a.cmd.position_rad[0] = target;
  for (int k = 0; k < 200; ++k) CHECK(a.cycle() == Status::ok);
  DOUBLES_EQUAL(target, a.state.position_rad[0], 0.01);
  CHECK(a.arm.deactivate().ok());
}

TEST(Cia402Backend, TheOffsetsCarryTheVelocityAndTheModelsTorqueAndTheDriveUsesThem) {
  // CSP: RPDO2 carries the command's velocity (0x60B1, velocity units at the motor) and the
  // joint model's torque (0x60B2, per mille of the rated torque at the motor), and the drive
  // feeds them forward: with the reference's own velocity a moving joint follows closer than
  // with the drive's difference of its targets (half a cycle behind).
  auto follow = [](bool offsets, std::uint32_t& vel, std::uint32_t& tq) {
    Cia402ArmOptions o = shipped();
    o.drives.offsets = offsets;
    const canopen::Cia402JointSpec j = o.drives.joints[0];
    const double rated = o.sim_drives[0].rated_torque_nm;
    Arm a(std::move(o));
    a.up();
    if (offsets) {  // RPDO2 mapped: the velocity and torque offsets; RPDO3 off
      std::uint32_t v = 0;
      const std::pair<canopen::ObjectAddress, std::uint32_t> want[] = {{{0x1401, 1}, 0x301},
                                                                       {{0x1601, 0}, 2},
                                                                       {{0x1601, 1}, 0x60B10020},
                                                                       {{0x1601, 2}, 0x60B20010}};
      for (const auto& [at, value] : want) {
        CHECK(a.arm.simulator().object(0, at, v));
        LONGS_EQUAL(value, v);
      }
      CHECK(a.arm.simulator().object(0, {0x1402, 1}, v));
      CHECK((v & canopen::kPdoInvalid) != 0);
    }
    const double q0 = a.state.position_rad[0];
    double sq = 0;
    for (int k = 0; k < 200; ++k) {
      const double t = k * 0.01;
      a.cmd.position_rad[0] = q0 + 0.2 * std::sin(2 * t);
      a.cmd.velocity_rad_s[0] = 0.4 * std::cos(2 * t);
      CHECK(a.cycle() == Status::ok);
      // The reading answers the command a cycle before.
      const double e = a.state.position_rad[0] - (q0 + 0.2 * std::sin(2 * (t - 0.01)));
      if (k > 20) sq += e * e;
    }
    a.cmd.model_nm[0] = 0.25;  // one cycle with a model torque: its encoding
    CHECK(a.cycle() == Status::ok);
    CHECK(a.arm.simulator().object(0, {0x60B1, 0}, vel));
    CHECK(a.arm.simulator().object(0, {0x60B2, 0}, tq));
    const double k = j.direction * j.gear_ratio;
    if (offsets) {
      LONGS_EQUAL(std::lround(0.4 * std::cos(2 * 1.99) * k * j.velocity_units_per_rad_s),
                  static_cast<std::int32_t>(vel));
      LONGS_EQUAL(std::lround(0.25 / k / rated * 1000), static_cast<std::int16_t>(tq));
    }
    CHECK(a.arm.deactivate().ok());
    return std::sqrt(sq / 179);
  };
  std::uint32_t vel = 0, tq = 0;
  const double with = follow(true, vel, tq);
  const double without = follow(false, vel, tq);
  LONGS_EQUAL(0, vel);  // never mapped: the drive's own value
  UT_PRINT(("CSP sine: RMS " + std::to_string(with * 1e3) + " mrad with the offsets, " +
            std::to_string(without * 1e3) + " mrad without")
               .c_str());
  CHECK(with < without);
}

TEST(Cia402Backend, ADriveThatIsNotCia402OrLacksTheModeIsRefusedNamingTheObject) {
  Cia402ArmOptions o = shipped();
  o.sim_drives[1].device_type = 0x00000191;  // CiA 401: I/O modules
  Arm a(std::move(o));
  Result<> r = a.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("shoulder (node 2): object 0x1000 (device type) is 0x0191: not a CiA 402 drive",
                  r.error().c_str());
  Cia402ArmOptions t = shipped();
  t.drives.mode = canopen::Cia402Mode::cst;
  t.sim_drives[2].supported_modes = 1u << 7;  // CSP only
  Arm b(std::move(t));
  r = b.arm.configure();
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS(
      "elbow (node 3): object 0x6502 (supported drive modes) does not offer cyclic "
      "synchronous torque (10)",
      r.error().c_str());
}

TEST(Cia402Backend, BusLoadAt100HzForThreeAndSixDrives) {
  // Per cycle: an RPDO (6 bytes) per drive, one SYNC, two TPDOs (6 bytes) per drive, the
  // host's heartbeat every other cycle, each drive's every fifth. Stuff bits counted exactly.
  for (std::size_t n : {3u, 6u}) {
    Cia402ArmOptions o = shipped();
    while (o.drives.joints.size() < n) {
      const std::size_t k = o.drives.joints.size();
      o.drives.joints.push_back(o.drives.joints[k - 3]);
      o.drives.joints.back().name += std::to_string(k);
      o.drives.joints.back().node = static_cast<std::uint8_t>(k + 1);
      o.sim_drives.push_back(o.sim_drives[k - 3]);
      o.sim_drives.back().node = static_cast<std::uint8_t>(k + 1);
    }
    Arm a(std::move(o));
    a.up();
    int lo = 1 << 30, hi = 0;
    for (int k = 0; k < 1000; ++k) {
      CHECK(a.cycle() == Status::ok);
      const int bits = a.arm.drives().bus_load().last_bits();
      if (k == 0) continue;  // the first read closes a cycle nothing was sent in
      lo = std::min(lo, bits);
      hi = std::max(hi, bits);
    }
    const auto& load = a.arm.drives().bus_load();
    const double nd = static_cast<double>(n);
    // Bounds from the frame lengths (can-protocols.md §5): 47 + 8·len .. 55 + 10·len bits.
    const double min_bits = nd * 3 * 95 + 47 + 0.5 * 55 + 0.2 * nd * 55;
    const double max_bits = nd * 3 * 115 + 55 + 0.5 * 65 + 0.2 * nd * 65;
    CHECK(load.mean_bits() >= min_bits && load.mean_bits() <= max_bits);
    std::printf("\n  %zu drives at 100 Hz, 1 Mbit/s: mean %.1f %%, cycles %.1f to %.1f %%", n,
                load.mean_percent(), lo / 100.0, hi / 100.0);
    CHECK(a.arm.deactivate().ok());
  }
}
