// HAL benchmarks: one loopback backend cycle (read + write: 3 MIT commands encoded and sent,
// 3 simulated actuators stepped 10 ms and answering, 3 replies decoded) on the in-process bus,
// the same with CiA 402 drives,
// against references measured in the same run: the bus alone carrying the same 6 frames
// (an echo listener instead of the simulator) and the codec alone. Figures: docs/can.md.
#include <benchmark/benchmark.h>

#include <cmath>
#include <string>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/bus_load.hpp"
#include "sketchbot/hal/can/inprocess_bus.hpp"
#include "sketchbot/hal/mit/mit_codec.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::backends;

// The CAN arm of config/can-arm.yaml on the in-process loopback bus: its MIT settings and the
// actuators its sim blocks describe.
Setup three_joint_loopback() {
  config::Diagnostics d("can-arm.yaml");
  auto cfg = load_setup(std::string(SKETCHBOT_SOURCE_DIR) + "/config/can-arm.yaml", d);
  if (!cfg) {
    std::fputs(d.format_all().c_str(), stderr);
    std::abort();
  }
  const auto& sc = std::get<SocketCanSetup>(cfg->backend);
  LoopbackOptions o;
  o.mit = sc.socketcan.can.mit;
  o.sim_joints = sc.sim_joints;
  o.bus = "inprocess";
  cfg->backend = std::move(o);
  return std::move(*cfg);
}

// Arg: simulator sub-step in µs (500: the configured default, 20 RK4 steps per joint per
// cycle; 10000: one step per cycle, so the figure is mostly the backend and the bus).
void BM_LoopbackCycle3Joints(benchmark::State& st) {
  Setup cfg = three_joint_loopback();
  std::get<LoopbackOptions>(cfg.backend).sim_substep_s = static_cast<double>(st.range(0)) * 1e-6;
  VirtualClock clock;
  auto be = *make_backend(cfg, clock);
  if (!be->configure().ok() || !be->activate().ok()) std::abort();
  JointState state;
  JointCommand cmd;
  long k = 0;
  for (auto _ : st) {
    for (std::size_t i = 0; i < 3; ++i) {
      cmd.position_rad[i] = 0.3 * std::sin(1e-3 * static_cast<double>(k) + static_cast<double>(i));
      cmd.kp[i] = 40;
      cmd.kd[i] = 1;
    }
    benchmark::DoNotOptimize(be->read(state));
    benchmark::DoNotOptimize(be->write(cmd));
    clock.advance_ns(10'000'000);
    ++k;
  }
  benchmark::DoNotOptimize(state.position_rad[0]);
}
BENCHMARK(BM_LoopbackCycle3Joints)->Arg(500)->Arg(10000);

// The same arm on CiA 402 drives (config/cia402-loopback.yaml): 3 RPDOs and a SYNC sent, 3
// simulated drives stepped 10 ms and answering with 6 TPDOs, the host heartbeat every other
// cycle. Arg: the simulator's sub-step in µs, as above.
void BM_Cia402Cycle3Drives(benchmark::State& st) {
  config::Diagnostics d("cia402-loopback.yaml");
  auto cfg = load_setup(std::string(SKETCHBOT_SOURCE_DIR) + "/config/cia402-loopback.yaml", d);
  if (!cfg) std::abort();
  std::get<Cia402ArmOptions>(cfg->backend).sim_substep_s = static_cast<double>(st.range(0)) * 1e-6;
  VirtualClock clock;
  auto be = *make_backend(*cfg, clock);
  if (!be->configure().ok() || !be->activate().ok()) std::abort();
  JointState state;
  JointCommand cmd;
  if (be->read(state) == Status::fault) std::abort();
  const auto start = state.position_rad;
  long k = 0;
  for (auto _ : st) {
    for (std::size_t i = 0; i < 3; ++i) {
      cmd.position_rad[i] = start[i] + 0.3 * std::sin(1e-3 * static_cast<double>(k));
    }
    benchmark::DoNotOptimize(be->read(state));
    benchmark::DoNotOptimize(be->write(cmd));
    clock.advance_ns(10'000'000);
    ++k;
  }
  benchmark::DoNotOptimize(state.position_rad[0]);
}
BENCHMARK(BM_Cia402Cycle3Drives)->Arg(500)->Arg(10000);

struct Echo final : can::FrameListener {
  can::InProcessEndpoint* out = nullptr;
  void on_frame(const can::RxFrame& f) noexcept override {
    can::Frame r = f.frame;
    r.can_id = 0;
    out->send(r);
  }
};

void BM_BusOnly6Frames(benchmark::State& st) {
  VirtualClock clock;
  can::InProcessBus bus(clock);
  Echo echo;
  const can::Filter cmds[] = {can::exact_standard_id(1), can::exact_standard_id(2),
                              can::exact_standard_id(3)};
  const can::Filter replies[] = {can::exact_standard_id(0)};
  echo.out = &bus.attach(cmds, false, &echo);
  can::InProcessEndpoint& host = bus.attach(replies, true);
  can::Frame f = can::make_frame(1, {1, 2, 3, 4, 5, 6, 7, 8});
  can::RxFrame rx;
  for (auto _ : st) {
    for (std::uint32_t id = 1; id <= 3; ++id) {
      f.can_id = id;
      host.send(f);
      benchmark::DoNotOptimize(host.receive(rx, 0));
    }
  }
  benchmark::DoNotOptimize(rx.frame.data[0]);
}
BENCHMARK(BM_BusOnly6Frames);

void BM_Codec3CommandsAnd3Replies(benchmark::State& st) {
  const mit::MitRanges r;
  can::Frame f{};
  mit::MitReply reply;
  double x = 0.1;
  for (auto _ : st) {
    for (int i = 0; i < 3; ++i) {
      mit::encode_command(1, mit::MitCommand{x, 0.5, 40, 1, 0.2}, r, f);
      f.len = 8;
      benchmark::DoNotOptimize(mit::decode_reply(f, r, mit::MitVariant::cubemars, reply));
      x += 1e-6;
    }
  }
  benchmark::DoNotOptimize(reply.position_rad);
}
BENCHMARK(BM_Codec3CommandsAnd3Replies);

void BM_FrameBits(benchmark::State& st) {
  can::Frame f = can::make_frame(0x123, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF});
  for (auto _ : st) {
    benchmark::DoNotOptimize(can::frame_bits(f));
    f.data[0]++;
  }
}
BENCHMARK(BM_FrameBits);

}  // namespace

BENCHMARK_MAIN();
