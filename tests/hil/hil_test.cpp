// Hardware-in-the-loop on a real vcan0 (run by run-hil.sh, on the host or inside user-mode
// Linux): the SocketCAN transport, the socketcan backend against sketch-sim in its own
// process, faults injected through sketch-sim, can-utils' candump reading the same bus.
#include <CppUTest/TestHarness.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "hil/hil_support.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/candump.hpp"
#include "sketchbot/hal/can/socketcan_transport.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/hal/socketcan/socketcan_backend.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::socketcan;
using namespace sketchbot::hal::backends;
using namespace sketchbot::test::hil;

namespace {

// Runs `cycles` cycles of read → position command → write, paced by `period_ms`: the
// target is approached on a ramp over the first half of the run, as a timed path would.
Status drive(Backend& be, double target, int cycles, int period_ms, JointState& state,
             int* degraded = nullptr) {
  JointCommand cmd;
  std::array<double, kMaxJoints> start{};
  Status worst = Status::ok;
  for (int k = 0; k < cycles; ++k) {
    Status s = be.read(state);
    if (k == 0) start = state.position_rad;
    if (s == Status::degraded && degraded != nullptr) ++*degraded;
    const double f = std::min(1.0, 2.0 * k / cycles);
    for (std::size_t i = 0; i < be.joint_count(); ++i) {
      cmd.position_rad[i] = start[i] + f * (target - start[i]);
      cmd.kp[i] = 60.0;  // stiff enough that the elbow's gravity load sags it < 10 mrad
      cmd.kd[i] = 1.5;
    }
    if (s != Status::fault) s = be.write(cmd);
    if (s == Status::fault) return s;
    if (s == Status::degraded) worst = s;
    sleep_ms(period_ms);
  }
  return worst;
}

}  // namespace

TEST_GROUP(HilTransport){};

TEST(HilTransport, FiltersTimestampsAndErrorFramesOnVcan) {
  can::SocketCanTransport a, b;
  CHECK_TEXT(a.open("vcan0", {}).ok(), "open a");
  const can::Filter only[] = {can::exact_standard_id(0x123)};
  const Result<> r = b.open("vcan0", only);
  CHECK_TEXT(r.ok(), r.error().c_str());
  CHECK(a.send(can::make_frame(0x124, {1})) == can::TxStatus::ok);
  CHECK(a.send(can::make_frame(0x123, {0xDE, 0xAD})) == can::TxStatus::ok);
  can::Frame busoff{};
  busoff.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  busoff.len = CAN_ERR_DLC;
  CHECK(a.send(busoff) == can::TxStatus::ok);
  can::RxFrame rx;
  CHECK(b.receive(rx, 200'000'000) == can::RxStatus::frame);
  STRCMP_EQUAL("123#DEAD", can::to_text(rx.frame).c_str());
  CHECK(rx.stamp_ns > 0);
  CHECK(b.receive(rx, 200'000'000) == can::RxStatus::frame);
  CHECK(can::decode_error_frame(rx.frame).bus_off);
  CHECK(b.receive(rx, 20'000'000) == can::RxStatus::timeout);  // 0x124 was filtered
  LONGS_EQUAL(1, b.stats().error_frames);
}

TEST(HilTransport, TheKernelDropCounterCountsAFullReceiveQueue) {
  can::SocketCanTransport a, b;
  CHECK(a.open("vcan0", {}).ok());
  const can::Filter only[] = {can::exact_standard_id(0x200)};
  CHECK(b.open("vcan0", only).ok());
  int sent = 0;
  for (int i = 0; i < 20000; ++i)
    sent += a.send(can::make_frame(0x200, {1, 2})) == can::TxStatus::ok;
  can::RxFrame rx;
  int got = 0;
  while (b.receive(rx, 10'000'000) == can::RxStatus::frame) ++got;
  CHECK(sent > got);
  // The kernel stamps its drop count on frames queued after the drops (candump -d reads it
  // the same way): one more frame brings the news.
  CHECK(a.send(can::make_frame(0x200, {3})) == can::TxStatus::ok);
  CHECK(b.receive(rx, 100'000'000) == can::RxStatus::frame);
  CHECK_EQUAL(static_cast<std::uint64_t>(sent - got), b.stats().kernel_drops);
}

TEST(HilTransport, AMissingInterfaceSaysHowToCreateIt) {
  can::SocketCanTransport t;
  const Result<> r = t.open("vcan7", {});
  CHECK(!r.ok());
  CHECK(r.error().find("ip link add dev vcan7 type vcan") != std::string::npos);
}

TEST_GROUP(HilBackend) {
  std::string dir;
  void setup() override {
    dir = test::temp_dir("hil");
  }
};

TEST(HilBackend, TracksAgainstSketchSimAndCandumpSeesTheSameFrames) {
  Setup cfg = load("config/vcan-hil.yaml");
  std::get<SocketCanSetup>(cfg.backend).socketcan.can.record_candump = dir + "/host.log";
  Child candump("candump", {"-L", "vcan0"}, dir + "/candump.log");
  Child sim(sim_program(), {"--iface", "vcan0", "--config", test::source("config/vcan-hil.yaml")});
  CHECK_TEXT(sim.wait_for("ready on vcan0", 5000), sim.output().c_str());
  sleep_ms(100);  // candump is listening too
  MonotonicClock clock;
  auto be = started(cfg, clock);
  JointState state;
  int degraded = 0;
  auto& mit = static_cast<SocketCanBackend&>(*be).mit();
  // The SocketCAN backend's read/write on a real bus, with the recorder's writer thread
  // running: not one allocation (any thread of this process counts).
  Status status = Status::ok;
  {
    test::AllocationCounter counter;
    status = drive(*be, 0.4, 300, 4, state, &degraded);
    LONGS_EQUAL(0, counter.count());
  }
  CHECK_TEXT(status != Status::fault, mit.describe_fault().c_str());
  for (std::size_t i = 0; i < 3; ++i) DOUBLES_EQUAL(0.4, state.position_rad[i], 0.01);
  // Degraded reads (a reply missing its wait inside user-mode Linux), printed: 0 of 300 with
  // nothing else running, 0-3 of 300 beside two CPU hogs (user-mode Linux at SCHED_FIFO 40 on
  // the host; docs/reliability.md). At normal priority the hogs made it 5 or more every run.
  std::printf("\n  %d of 300 reads degraded", degraded);
  CHECK(degraded < 5);
  CHECK(be->deactivate().ok());
  LONGS_EQUAL(0, mit.bus_health().unexpected);
  LONGS_EQUAL(0, mit.bus_health().parse_errors);
  CHECK(mit.bus_health().load.max_percent() > 0);
  be->close();
  sleep_ms(100);
  LONGS_EQUAL(0, sim.stop());
  CHECK_TEXT(sim.output().find("0 ignored, 0 send failures") != std::string::npos,
             sim.output().c_str());
  candump.stop();
  // can-utils' candump and our recorder saw the same frames: the same commands in the same
  // order, and the same replies in the same order. (Between the two streams the order may
  // differ: candump sees a reply as soon as the simulator sends it, our log when the backend
  // reads it, after the rest of its slot's commands.)
  auto split = [](const std::vector<std::string>& frames, std::vector<std::string>& commands,
                  std::vector<std::string>& replies) {
    for (const std::string& f : frames) {
      const bool command =
          f.rfind("001#", 0) == 0 || f.rfind("002#", 0) == 0 || f.rfind("003#", 0) == 0;
      (command ? commands : replies).push_back(f);
    }
  };
  std::vector<std::string> their_cmds, their_replies, our_cmds, our_replies;
  split(frames_of(test::read_file(dir + "/candump.log")), their_cmds, their_replies);
  split(frames_of(test::read_file(dir + "/host.log")), our_cmds, our_replies);
  CHECK(our_cmds.size() >= 900);
  LONGS_EQUAL(our_cmds.size(), their_cmds.size());
  LONGS_EQUAL(our_replies.size(), their_replies.size());
  CHECK(our_cmds == their_cmds);
  CHECK(our_replies == their_replies);
}

// sketch-sim with one injected fault, and the socketcan backend driven against it until the
// backend reports a fault (or 100 cycles pass); returns the backend's MIT core.
struct FaultRun {
  MonotonicClock clock;
  std::unique_ptr<Backend> be;
  Status status = Status::ok;

  explicit FaultRun(const std::string& fault) {
    Child sim(sim_program(), {"--iface", "vcan0", "--config", test::source("config/vcan-hil.yaml"),
                              "--fault", fault});
    CHECK_TEXT(sim.wait_for("ready", 5000), sim.output().c_str());
    be = started(load("config/vcan-hil.yaml"), clock);
    JointState state;
    status = drive(*be, 0.2, 100, 2, state);
    (void)be->deactivate();  // best effort: a faulty actuator does not confirm
  }
  mit::MitCanBackend& mit() { return static_cast<SocketCanBackend&>(*be).mit(); }
};

TEST(HilBackend, ASilentActuatorIsAFaultNamingIt) {
  FaultRun run("silent,joint=RElbowRoll,after=20");
  CHECK(run.status == Status::fault);
  CHECK(run.mit().fault() == mit::MitFault::silent_joint);
  CHECK(run.mit().describe_fault().find("RElbowRoll (CAN id 0x003)") != std::string::npos);
}

TEST(HilBackend, BusOffFromTheSimulatorIsAFault) {
  FaultRun run("bus-off,after=30");
  CHECK(run.status == Status::fault);
  CHECK(run.mit().fault() == mit::MitFault::bus_off);
}

TEST(HilBackend, GarbageRepliesAreCountedNotCrashedOn) {
  FaultRun run("garbage,joint=RShoulderRoll,after=10");
  CHECK(run.status == Status::fault);
  CHECK(run.mit().bus_health().parse_errors >= 3);
  LONGS_EQUAL(1, run.mit().fault_joint());
}

TEST(HilBackend, TheLoopbackBackendRunsItsSimulatorOnVcanToo) {
  Setup cfg = load("config/loopback.yaml");
  auto& loopback = std::get<LoopbackOptions>(cfg.backend);
  loopback.bus = "vcan0";
  cfg.robot.loop.clock = config::ClockMode::real;
  // Inside user-mode Linux on a loaded machine a reply can miss the in-process timing the
  // shipped config is tuned for: wait longer, as config/vcan-hil.yaml does.
  loopback.mit.reply_timeout_ns = 4'000'000;
  loopback.mit.silent_cycles = 10;
  MonotonicClock clock;
  auto be = started(cfg, clock);
  JointState state;
  CHECK(be->read(state) != Status::fault);
  DOUBLES_EQUAL(1.0, state.position_rad[0], 2e-3);
  CHECK(drive(*be, 0.3, 200, 3, state) != Status::fault);
  DOUBLES_EQUAL(0.3, state.position_rad[3], 0.02);
  CHECK(be->deactivate().ok());
}

TEST_GROUP(HilSketchd) {
  std::string dir;
  void setup() override {
    dir = test::temp_dir("hil-sketchd");
  }
};

TEST(HilSketchd, DrawsASquareAgainstSketchSimOnVcan) {
  std::ofstream(dir + "/square.yaml") << "version: 1\nunits: m\nframe: table\nstrokes:\n"
                                         "  - points: [[0.03, 0.02], [0.09, 0.02], [0.09, 0.06], "
                                         "[0.03, 0.06], [0.03, 0.02]]\n";
  Child sim(sim_program(), {"--iface", "vcan0", "--config", test::source("config/vcan-hil.yaml")});
  CHECK_TEXT(sim.wait_for("ready on vcan0", 5000), sim.output().c_str());
  const auto r = test::run_process(test::bin("sketchd"),
                                   {"--config", test::source("config/vcan-hil.yaml"), "--plan",
                                    dir + "/square.yaml", "--log", dir + "/log.csv"});
  CHECK_TEXT(r.exit_code == 0, (r.out + r.err).c_str());
  STRCMP_CONTAINS("sketchd: done after", r.out.c_str());
  // Inside user-mode Linux timing is loose; the arm still draws within a millimetre.
  const auto at = r.out.find("tracking (pen down, table frame): RMS ");
  CHECK(at != std::string::npos);
  const double rms_mm = std::stod(r.out.substr(at + 38));
  CHECK_TEXT(rms_mm < 1.0, r.out.c_str());
  UT_PRINT(("HIL MIT square on vcan0: " + r.out.substr(at, r.out.find('\n', at) - at)).c_str());
  LONGS_EQUAL(0, sim.stop());
  CHECK_TEXT(sim.output().find("0 ignored") != std::string::npos, sim.output().c_str());
}
