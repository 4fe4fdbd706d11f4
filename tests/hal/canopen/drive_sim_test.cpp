// The simulated CiA 402 drive as a standard drive must behave, driven frame by frame through
// the SDO client and raw frames on an in-process bus: its state machine's every transition,
// SDO transfers (expedited, segmented, aborted, unanswered), PDO remapping by the rules of
// CiA 301, and its own guard when the host's heartbeat stops.
#include <CppUTest/TestHarness.h>

#include <memory>
#include <vector>

#include "sketchbot/hal/can/inprocess_bus.hpp"
#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/canopen/sdo_client.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::canopen;
using sketchbot::hal::canopen::sim::DriveSimulator;
using sketchbot::hal::canopen::sim::DriveSpec;

namespace {

DriveSpec drive(std::uint8_t node) {
  DriveSpec d;
  d.name = "j" + std::to_string(node);
  d.node = node;
  d.plant.inertia_kg_m2 = 0.01;
  d.plant.viscous_nm_s_rad = 0.05;
  d.plant.torque_limit_nm = 5;
  d.rated_torque_nm = 5;
  d.servo_kp = 36;
  d.servo_kd = 1.2;
  return d;
}

struct Bench {
  VirtualClock clock;
  can::InProcessBus bus{clock};
  std::unique_ptr<DriveSimulator> sim;
  can::InProcessEndpoint* host = nullptr;
  std::unique_ptr<SdoClient> sdo;
  std::vector<can::Frame> other;  // frames the SDO client passed on, and read() collects

  explicit Bench(std::vector<DriveSpec> drives, std::vector<sim::Fault> faults = {}) {
    sim = std::make_unique<DriveSimulator>(std::move(drives), 0.0005, clock);
    for (const auto& f : faults) sim->inject(f);
    auto& ep = bus.attach(sim->filters(), false, sim.get());
    sim->connect(ep);
    host = &bus.attach({}, true);
    sdo = std::make_unique<SdoClient>(
        *host, clock, 10'000'000, [this](const can::RxFrame& rx) { other.push_back(rx.frame); });
    sim->power_on();
  }
  void send(const can::Frame& f) { CHECK(host->send(f) == can::TxStatus::ok); }
  std::vector<can::Frame> drain() {
    std::vector<can::Frame> out = other;
    other.clear();
    can::RxFrame rx;
    while (host->receive(rx, 0) == can::RxStatus::frame) out.push_back(rx.frame);
    return out;
  }
  void step_ms(int ms) {
    for (int k = 0; k < ms; ++k) {
      clock.advance_ns(1'000'000);
      sim->poll();
    }
  }
  // RPDO1 with the default mapping (the controlword alone), then SYNC.
  void controlword(std::uint16_t cw) {
    send(can::make_frame(rpdo_id(1, 1),
                         {static_cast<std::uint8_t>(cw), static_cast<std::uint8_t>(cw >> 8)}));
    send(sync_frame());
  }
};

}  // namespace

TEST_GROUP(DriveSim){};

TEST(DriveSim, BootsIntoPreOperationalWithABootUp) {
  Bench b({drive(1)});
  const auto frames = b.drain();
  CHECK(!frames.empty());
  STRCMP_EQUAL("701#00", can::to_text(frames[0]).c_str());
  CHECK(b.sim->nmt(0) == NmtState::pre_operational);
  CHECK(b.sim->state(0) == DriveState::switch_on_disabled);
}

TEST(DriveSim, ALateBootUpComesLateAndNothingIsHeardBefore) {
  Bench b({drive(1)}, {{sim::FaultKind::late_boot, 0, {0, 0}, 0, 300'000'000}});
  CHECK(b.drain().empty());
  b.send(nmt_frame(NmtCommand::start, 1));  // ignored: still booting
  b.step_ms(299);
  CHECK(b.drain().empty());
  b.step_ms(2);
  const auto f = b.drain();
  LONGS_EQUAL(1, f.size());
  STRCMP_EQUAL("701#00", can::to_text(f[0]).c_str());
  CHECK(b.sim->nmt(0) == NmtState::pre_operational);
}

TEST(DriveSim, SdoExpeditedAndSegmentedTransfers) {
  Bench b({drive(1)});
  auto type = b.sdo->read(1, {0x1000, 0}, 4);
  CHECK_TEXT(type.ok(), type.error().c_str());
  LONGS_EQUAL(0x00020192, *type);
  auto name = b.sdo->upload(1, {0x1008, 0});  // longer than 4 bytes: segmented
  CHECK_TEXT(name.ok(), name.error().c_str());
  STRCMP_EQUAL("sketchbot simulated CiA 402 drive",
               std::string(name->begin(), name->end()).c_str());
  CHECK(b.sdo->stats().segments >= 5);
  // Segmented download of a 4-byte value, as some clients send even short ones.
  const std::uint8_t v[] = {0x10, 0x27, 0, 0};
  CHECK(b.sdo->download_segmented(1, {0x6065, 0}, v).ok());
  std::uint32_t kept = 0;
  CHECK(b.sim->object(0, {0x6065, 0}, kept));
  LONGS_EQUAL(10000, kept);
  CHECK(b.sdo->write_checked(1, {0x1017, 0}, 50, 2).ok());
}

TEST(DriveSim, SdoAbortsNameTheReason) {
  Bench b({drive(1)});
  auto r = b.sdo->read(1, {0x2100, 0}, 4, "no such object");
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS(
      "node 1: SDO read 0x2100:00 (no such object): aborted by the drive: object does "
      "not exist in the object dictionary (0x06020000)",
      r.error().c_str());
  CHECK_FALSE(b.sdo->read(1, {0x1018, 9}, 4).ok());
  LONGS_EQUAL(abort_code::no_sub, b.sdo->last_abort());
  Result<> w = b.sdo->write(1, {0x6041, 0}, 0, 2, "statusword");
  STRCMP_CONTAINS("attempt to write a read-only object (0x06010002)", w.error().c_str());
  w = b.sdo->write(1, {0x6060, 0}, 8, 2);  // a 1-byte object written with 2 bytes
  LONGS_EQUAL(abort_code::length_mismatch, b.sdo->last_abort());
  w = b.sdo->write(1, {0x6060, 0}, 5, 1);  // mode 5 is not supported
  LONGS_EQUAL(abort_code::bad_value, b.sdo->last_abort());
  CHECK(b.sdo->write_checked(1, {0x6060, 0}, 8, 1).ok());
}

TEST(DriveSim, AnUnansweredSdoTimesOutAndIsAborted) {
  Bench b({drive(1)}, {{sim::FaultKind::no_sdo_reply, 0, {0, 0}, 0, 0}});
  auto r = b.sdo->read(1, {0x1000, 0}, 4, "device type");
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("node 1: SDO read 0x1000:00 (device type): no answer within 10 ms",
                  r.error().c_str());
  LONGS_EQUAL(1, b.sdo->stats().timeouts);
}

TEST(DriveSim, PdosAreRemappedOnlyByTheRules) {
  Bench b({drive(1)});
  // TPDO1 is valid at power-on: its mapping cannot change until it is made invalid.
  Result<> r = b.sdo->write(1, {0x1A00, 0}, 0, 1);
  LONGS_EQUAL(abort_code::incompatible, b.sdo->last_abort());
  CHECK(b.sdo->write(1, {0x1800, 1}, kPdoInvalid | 0x181, 4).ok());
  CHECK(b.sdo->write(1, {0x1A00, 0}, 0, 1).ok());
  // An object that cannot be mapped, a wrong length, more than 64 bits: refused.
  r = b.sdo->write(1, {0x1A00, 1}, pdo_map_entry(0x6065, 0, 32), 4);
  LONGS_EQUAL(abort_code::not_mappable, b.sdo->last_abort());
  r = b.sdo->write(1, {0x1A00, 1}, pdo_map_entry(0x6041, 0, 32), 4);
  LONGS_EQUAL(abort_code::not_mappable, b.sdo->last_abort());
  for (std::uint8_t s = 1; s <= 3; ++s) {
    CHECK(b.sdo->write(1, {0x1A00, s}, pdo_map_entry(0x6064, 0, 32), 4).ok());
  }
  r = b.sdo->write(1, {0x1A00, 0}, 3, 1);
  LONGS_EQUAL(abort_code::pdo_too_long, b.sdo->last_abort());
  // {statusword, position} on SYNC.
  CHECK(b.sdo->write(1, {0x1A00, 1}, pdo_map_entry(0x6041, 0, 16), 4).ok());
  CHECK(b.sdo->write(1, {0x1A00, 0}, 2, 1).ok());
  CHECK(b.sdo->write(1, {0x1800, 2}, 1, 1).ok());
  CHECK(b.sdo->write(1, {0x1800, 1}, 0x181, 4).ok());
  // A valid PDO's COB-ID cannot move to another id.
  r = b.sdo->write(1, {0x1800, 1}, 0x191, 4);
  LONGS_EQUAL(abort_code::bad_value, b.sdo->last_abort());
  b.send(nmt_frame(NmtCommand::start, 1));
  b.drain();
  b.send(sync_frame());
  bool seen = false;
  for (const can::Frame& f : b.drain()) {
    if (can::frame_id(f) != 0x181) continue;
    seen = true;
    LONGS_EQUAL(6, f.len);
    LONGS_EQUAL(0x0240, get_le(&f.data[0], 2));  // switch on disabled, remote
  }
  CHECK(seen);
}

TEST(DriveSim, EveryStateMachineTransition) {
  Bench b({drive(1)});
  b.send(nmt_frame(NmtCommand::start, 1));
  using S = DriveState;
  struct Step {
    std::uint16_t cw;
    S then;
  };
  // CiA 402's transitions 2, 3, 4, 5, 6, 7 (from ready), 2, 3, 4, 11 (quick stop), 12 (then
  // switch on disabled once stopped), 2, 3, 4, 8 (shutdown from enabled), 2, 3, 10 (disable
  // voltage from switched on), 2, 3, 4, 9 (disable voltage from enabled).
  const Step steps[] = {
      {0x06, S::ready_to_switch_on}, {0x07, S::switched_on},        {0x0F, S::operation_enabled},
      {0x07, S::switched_on},        {0x06, S::ready_to_switch_on}, {0x00, S::switch_on_disabled},
      {0x06, S::ready_to_switch_on}, {0x07, S::switched_on},        {0x0F, S::operation_enabled},
      {0x02, S::quick_stop_active},  {0x06, S::ready_to_switch_on}, {0x07, S::switched_on},
      {0x0F, S::operation_enabled},  {0x06, S::ready_to_switch_on}, {0x07, S::switched_on},
      {0x00, S::switch_on_disabled}, {0x06, S::ready_to_switch_on}, {0x07, S::switched_on},
      {0x0F, S::operation_enabled},  {0x00, S::switch_on_disabled},
  };
  for (const Step& s : steps) {
    if (b.sim->state(0) == S::quick_stop_active) {
      b.step_ms(150);  // the quick stop brakes, then switches the power off (0x605A = 2)
      CHECK(b.sim->state(0) == S::switch_on_disabled);
    }
    b.controlword(s.cw);
    CHECK_TEXT(b.sim->state(0) == s.then, to_string(b.sim->state(0)));
  }
  // A drive powered up in Fault needs the rising edge of bit 7 (transition 15).
  Bench f({drive(1)}, {{sim::FaultKind::boot_in_fault, 0, {0, 0}, 0, 0}});
  f.send(nmt_frame(NmtCommand::start, 1));
  CHECK(f.sim->state(0) == S::fault);
  f.controlword(0x06);
  CHECK(f.sim->state(0) == S::fault);
  f.controlword(0x80);
  CHECK(f.sim->state(0) == S::switch_on_disabled);
}

TEST(DriveSim, ItQuickStopsOnItsOwnWhenTheHostsHeartbeatStops) {
  Bench b({drive(1)});
  CHECK(b.sdo->write(1, {0x1016, 1}, 0x007F0032, 4).ok());  // watch node 127, 50 ms
  CHECK(b.sdo->write(1, {0x6007, 0}, 3, 2).ok());           // quick stop on losing it
  b.send(nmt_frame(NmtCommand::start, 1));
  for (int cw : {0x06, 0x07, 0x0F}) b.controlword(static_cast<std::uint16_t>(cw));
  CHECK(b.sim->state(0) == DriveState::operation_enabled);
  b.send(heartbeat_frame(127, NmtState::operational));
  const std::int64_t last = b.clock.now_ns();
  b.step_ms(50);
  CHECK(b.sim->state(0) == DriveState::operation_enabled);  // not yet: 50 ms is allowed
  b.step_ms(1);
  CHECK(b.sim->state(0) == DriveState::quick_stop_active);
  const sim::DriveRecord& r = b.sim->record(0);
  LONGS_EQUAL(51'000'000, r.left_enabled_at_ns - last);
  STRCMP_EQUAL("heartbeat loss", r.left_because);
  LONGS_EQUAL(0x8130, r.last_emcy);
  bool emcy = false;
  for (const can::Frame& f : b.drain()) emcy |= can::to_text(f) == "081#3081110000000000";
  CHECK(emcy);
  b.step_ms(100);
  CHECK(b.sim->state(0) == DriveState::switch_on_disabled);  // then the power goes off
}

namespace {

// A server that answers every upload for the object after the one asked (a drive's bug, or a
// stale reply): the client must not take that value for the one it asked for.
struct OffByOneServer final : can::FrameListener {
  can::Transport* out = nullptr;
  void on_frame(const can::RxFrame& rx) noexcept override {
    const SdoMessage m = decode_sdo_request(rx.frame);
    if (m.kind != SdoKind::upload_initiate) return;
    const std::uint8_t data[2] = {0x34, 0x12};
    (void)out->send(sdo_upload_expedited(
        1, {m.object.index, static_cast<std::uint8_t>(m.object.sub + 1)}, data));
  }
};

}  // namespace

TEST(DriveSim, AnUploadAnsweredForAnotherObjectIsRefused) {
  VirtualClock clock;
  can::InProcessBus bus{clock};
  OffByOneServer server;
  const can::Filter f = can::exact_standard_id(sdo_request_id(1));
  auto& ep = bus.attach(std::span<const can::Filter>(&f, 1), false, &server);
  server.out = &ep;
  auto& host = bus.attach({}, true);
  SdoClient sdo(host, clock, 10'000'000, [](const can::RxFrame&) {});
  auto r = sdo.read(1, {0x6041, 0}, 2, "statusword");
  CHECK_FALSE(r.ok());
  STRCMP_CONTAINS("node 1: SDO read 0x6041:00 (statusword): the drive answered for 0x6041:01",
                  r.error().c_str());
}
