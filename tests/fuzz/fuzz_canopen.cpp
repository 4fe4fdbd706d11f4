// libFuzzer target: CANopen frames from a hostile bus. The input is a run of 11-byte records
// (id low byte, id high bits, length, 8 data bytes), each one a classic frame:
//   1. every decoder (SDO request and response, EMCY, heartbeat, the statusword) on it, with
//      their invariants (lengths within the frame, node ids 1..127, a state for every word);
//   2. all of them sent onto an in-process bus where two simulated CiA 402 drives (their SDO
//      server, NMT, PDO mapping, state machine) and the CiA 402 backend (configured and
//      enabled against them; its TPDO, EMCY and heartbeat handling) hear them, with cycles
//      run in between. Every SDO answer a drive sends must decode as one; every state the
//      backend reads is finite.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <memory>
#include <vector>

#include "sketchbot/hal/can/inprocess_bus.hpp"
#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/canopen/cia402.hpp"
#include "sketchbot/hal/canopen/cia402_backend.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"

namespace {

using namespace sketchbot::hal;
using namespace sketchbot::hal::canopen;

void check_decoders(const can::Frame& f) {
  for (const SdoMessage& m : {decode_sdo_request(f), decode_sdo_response(f)}) {
    if (m.length > 7) __builtin_trap();
    if (m.expedited && m.kind != SdoKind::upload_segment && m.length > 4) __builtin_trap();
  }
  Emcy e;
  if (decode_emcy(f, e) && (e.node < 1 || e.node > 127)) __builtin_trap();
  Heartbeat h;
  if (decode_heartbeat(f, h) && (h.node < 1 || h.node > 127)) __builtin_trap();
  const std::uint16_t sw = static_cast<std::uint16_t>(f.data[0] | f.data[1] << 8);
  const DriveState s = decode_statusword(sw);
  if (to_string(s)[0] == '?') __builtin_trap();
  for (DriveGoal g : {DriveGoal::operation_enabled, DriveGoal::switch_on_disabled}) {
    const std::uint16_t cw = next_controlword(s, g, sw);
    if ((cw & ~0x008Fu) != 0) __builtin_trap();
  }
}

// Watches the drives' SDO answers: each must decode as a server response. The frame the
// attacker is sending now is not a drive's.
class SdoWatch final : public can::FrameListener {
 public:
  const can::Frame* attacking = nullptr;
  void on_frame(const can::RxFrame& rx) noexcept override {
    if (attacking != nullptr && std::memcmp(attacking, &rx.frame, sizeof rx.frame) == 0) return;
    const std::uint32_t id = can::frame_id(rx.frame);
    if (id > 0x580 && id <= 0x5FF && decode_sdo_response(rx.frame).kind == SdoKind::invalid) {
      __builtin_trap();
    }
  }
};

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  constexpr std::size_t kRecord = 11;
  std::vector<can::Frame> frames;
  for (std::size_t at = 0; at + kRecord <= size && frames.size() < 64; at += kRecord) {
    can::Frame f{};
    f.can_id = (data[at] | (data[at + 1] & 0x07u) << 8);
    f.len = static_cast<std::uint8_t>(data[at + 2] % 9);
    std::memcpy(f.data, data + at + 3, 8);
    check_decoders(f);
    frames.push_back(f);
  }
  if (frames.empty()) return 0;

  VirtualClock clock;
  can::InProcessBus bus(clock);
  std::vector<sim::DriveSpec> specs(2);
  for (std::size_t i = 0; i < specs.size(); ++i) {
    specs[i].name = i == 0 ? "a" : "b";
    specs[i].node = static_cast<std::uint8_t>(i + 1);
    specs[i].plant.inertia_kg_m2 = 0.01;
    specs[i].plant.viscous_nm_s_rad = 0.05;
    specs[i].plant.torque_limit_nm = 2;
  }
  sim::DriveSimulator drives(specs, 0.001, clock);
  can::InProcessEndpoint& sim_ep = bus.attach(drives.filters(), false, &drives);
  drives.connect(sim_ep);
  SdoWatch watch;
  bus.attach({}, false, &watch);
  Cia402Options o;
  for (const sim::DriveSpec& s : specs) {
    Cia402JointSpec j;
    j.name = s.name;
    j.node = s.node;
    o.joints.push_back(j);
  }
  o.boot_timeout_ns = 20'000'000;
  const auto host_filters = Cia402Backend::filters(o);
  can::InProcessEndpoint& host = bus.attach(host_filters, true);
  can::InProcessEndpoint& attacker = bus.attach({}, false);
  Cia402Backend backend("fuzz", o, host, clock, Pacing::lockstep, [&] { drives.poll(); });
  drives.power_on();
  // Half the frames before the backend starts (start-up under a hostile bus), half after.
  const std::size_t half = frames.size() / 2;
  auto attack = [&](const can::Frame& f) {
    watch.attacking = &f;
    (void)attacker.send(f);
    watch.attacking = nullptr;
  };
  for (std::size_t i = 0; i < half; ++i) attack(frames[i]);
  if (!backend.configure().ok() || !backend.activate().ok()) return 0;
  JointState state;
  JointCommand cmd;
  for (std::size_t i = half; i < frames.size(); ++i) {
    attack(frames[i]);
    clock.advance_ns(10'000'000);
    (void)backend.read(state);
    for (std::size_t k = 0; k < 2; ++k) {
      if (!std::isfinite(state.position_rad[k]) || !std::isfinite(state.velocity_rad_s[k]) ||
          !std::isfinite(state.effort_nm[k]))
        __builtin_trap();
    }
    (void)backend.write(cmd);
  }
  (void)backend.deactivate();
  return 0;
}
