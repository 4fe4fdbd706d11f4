// Hardware-in-the-loop for CiA 402 drives on a real vcan0: the cia402 protocol of the
// socketcan backend against sketch-sim --protocol cia402 in its own process, candump logs
// read by can-utils, sketchd drawing, and the drives guarding themselves when sketchd is
// killed or a drive falls silent (docs/can.md, docs/reliability.md).
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "hil/hil_support.hpp"
#include "sketchbot/hal/backends/cia402_arm.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::backends;
using namespace sketchbot::test::hil;

namespace {

// config/cia402-arm.yaml for inside user-mode Linux: no real-time settings (one CPU, protocol
// tests, not timing). Each cycle there costs sketch-sim four received and six sent frames, and
// under user-mode Linux every one of those system calls is slow: the TPDOs' wait is 8 ms of the
// 10 ms cycle (at 6 ms, on a slower host, the third drive's TPDO came after it in 16 of 300
// cycles with nothing else running, 93 beside other tests), and six late cycles in a row (not
// three) are a feedback timeout. The host process there can stall for 140 ms (measured in candump
// logs): where the host lives on, the drives wait `heartbeat_timeout_ms` for its heartbeat (the
// tests say which), not the shipped 50 ms.
std::string hil_config(const std::string& dir, int heartbeat_timeout_ms) {
  std::string text = test::read_file(test::source("config/cia402-arm.yaml"));
  auto replace = [&](const std::string& from, const std::string& to) {
    const auto at = text.find(from);
    if (at == std::string::npos) FAIL(("cia402-arm.yaml lacks '" + from + "'").c_str());
    text.replace(at, from.size(), to);
  };
  replace("  priority: 80\n  cpu: 1\n  lock_memory: true\n",
          "  priority: 0\n  cpu: -1\n  lock_memory: false\n");
  replace("  overrun: {fault_after: 5, window_cycles: 100}",
          "  overrun: {fault_after: 50, window_cycles: 100}");
  // The set-up's SDO writes (configure, before anything moves) wait for the same stalls.
  replace("  reply_timeout_s: 0.002", "  reply_timeout_s: 0.008\n  sdo_timeout_s: 0.5");
  replace("  silent_cycles: 5", "  silent_cycles: 10");
  replace("  heartbeat_timeout_ms: 50",
          "  heartbeat_timeout_ms: " + std::to_string(heartbeat_timeout_ms));
  text += "\nsafety:\n  feedback_timeout_cycles: 6\n";
  const std::string path = dir + "/cia402-hil-" + std::to_string(heartbeat_timeout_ms) + ".yaml";
  std::ofstream(path) << text;
  return path;
}

Setup load_path(const std::string& path) {
  config::Diagnostics d(path);
  auto s = hal::backends::load_setup(path, d);
  if (!s) FAIL(d.format_all().c_str());
  return std::move(*s);
}

// sketch-sim's summary line of a drive ("left Operation enabled (WHY) N ms after the host's
// last heartbeat"): why it left and how long after; "" and -1 when it says neither.
struct Left {
  std::string because;
  double after_ms = -1;
};
Left left_of(const std::string& out, const std::string& joint) {
  Left l;
  std::istringstream in(out);
  std::string line;
  const std::string key = "left Operation enabled (";
  while (std::getline(in, line)) {
    if (line.find("  " + joint + " ") != 0) continue;
    const auto at = line.find(key);
    if (at == std::string::npos) continue;
    const auto close = line.find(')', at + key.size());
    if (close == std::string::npos) continue;
    l.because = line.substr(at + key.size(), close - at - key.size());
    const auto ms = line.find(" ms after", close);
    if (ms != std::string::npos) {
      const auto num = line.rfind(' ', ms - 1);
      l.after_ms = std::stod(line.substr(num + 1, ms - num - 1));
    }
  }
  return l;
}

std::string square_plan(const std::string& dir, int laps) {
  std::string pts;
  for (int k = 0; k < laps; ++k) pts += "[0.03, 0.02], [0.09, 0.02], [0.09, 0.06], [0.03, 0.06], ";
  pts += "[0.03, 0.02]";
  const std::string path = dir + "/square.yaml";
  std::ofstream(path) << "version: 1\nunits: m\nframe: table\nstrokes:\n  - points: [" << pts
                      << "]\n";
  return path;
}

}  // namespace

constexpr int kLongTimeout_ms = 500;  // the host lives on: its stalls must not trip the drives

TEST_GROUP(HilCia402) {
  std::string dir, cfg;
  void setup() override {
    dir = test::temp_dir("hil-cia402");
    cfg = hil_config(dir, kLongTimeout_ms);
  }
};

TEST(HilCia402, TheBackendDrivesSketchSimsDrivesAndCanUtilsReadsTheLog) {
  Setup s = load_path(cfg);
  auto& arm = std::get<Cia402ArmOptions>(s.backend);
  arm.record_candump = dir + "/host.log";
  // With candump and the recorder writing too, sketch-sim is not always scheduled within the
  // TPDOs' wait: late TPDOs are counted (missed) here, not a fault. Measured with user-mode
  // Linux at FIFO 40 pinned to one CPU (run-hil.sh): 0 of 300 per drive in 6 runs, idle and
  // under two CPU hogs with the other real-clock suites beside; 99-119 before the pin. The
  // bound is 5 % of the cycles.
  arm.drives.silent_cycles = 20;
  Child candump("candump", {"-L", "vcan0"}, dir + "/candump.log");
  Child sim(sim_program(), {"--iface", "vcan0", "--config", cfg, "--protocol", "cia402"});
  CHECK_TEXT(sim.wait_for("ready on vcan0 (3 drives)", 5000), sim.output().c_str());
  sleep_ms(100);
  MonotonicClock clock;
  const auto owned = started(s, clock);
  Backend& be = *owned;
  JointState state;
  JointCommand cmd;
  CHECK(be.read(state) != Status::fault);
  const auto start = state.position_rad;
  Status worst = Status::ok;
  {
    test::AllocationCounter counter;
    for (int k = 0; k < 300; ++k) {
      const double f = std::min(1.0, k / 150.0);
      for (std::size_t i = 0; i < 3; ++i) cmd.position_rad[i] = start[i] + f * 0.2;
      worst = hal::worst(worst, be.read(state));
      worst = hal::worst(worst, be.write(cmd));
      sleep_ms(4);
    }
    LONGS_EQUAL(0, counter.count());
  }
  auto& drives = static_cast<Cia402Arm&>(be).drives();
  CHECK_TEXT(worst != Status::fault, drives.describe_fault().c_str());
  for (std::size_t i = 0; i < 3; ++i) {
    std::printf("\n  %s: %llu of 300 cycles' TPDOs came after the wait",
                arm.drives.joints[i].name.c_str(),
                static_cast<unsigned long long>(drives.joint_health(i).missed));
    CHECK(drives.joint_health(i).missed < 15);
  }
  for (std::size_t i = 0; i < 3; ++i) DOUBLES_EQUAL(start[i] + 0.2, state.position_rad[i], 0.02);
  CHECK(be.deactivate().ok());
  be.close();
  sleep_ms(100);
  LONGS_EQUAL(0, sim.stop());
  candump.stop();
  for (const char* j : {"base_yaw", "shoulder", "elbow"}) {
    STRCMP_EQUAL("controlword", left_of(sim.output(), j).because.c_str());
  }
  // Both logs parse, carry the same SYNCs, and can-utils' own log2long reads ours.
  const auto theirs = frames_of(test::read_file(dir + "/candump.log"));
  const auto ours = frames_of(test::read_file(dir + "/host.log"));
  auto syncs = [](const std::vector<std::string>& v) {
    return std::count(v.begin(), v.end(), std::string("080#"));
  };
  CHECK(syncs(ours) >= 300);
  LONGS_EQUAL(syncs(ours), syncs(theirs));
  const auto l = test::run_process("/bin/sh", {"-c", "log2long < " + dir + "/host.log | wc -l"});
  LONGS_EQUAL_TEXT(static_cast<long>(ours.size()), std::stol(l.out), l.err.c_str());
}

TEST(HilCia402, SketchdDrawsAgainstSketchSim) {
  Child sim(sim_program(), {"--iface", "vcan0", "--config", cfg, "--protocol", "cia402"});
  CHECK_TEXT(sim.wait_for("ready on vcan0", 5000), sim.output().c_str());
  const auto r = test::run_process(
      test::bin("sketchd"),
      {"--config", cfg, "--plan", square_plan(dir, 1), "--log", dir + "/log.csv"});
  CHECK_TEXT(r.exit_code == 0, (r.out + r.err).c_str());
  const auto at = r.out.find("tracking (pen down, table frame): RMS ");
  CHECK(at != std::string::npos);
  CHECK_TEXT(std::stod(r.out.substr(at + 38)) < 1.0, r.out.c_str());
  UT_PRINT(("HIL CiA 402 square on vcan0: " + r.out.substr(at, r.out.find('\n', at) - at)).c_str());
  LONGS_EQUAL(0, sim.stop());
}

TEST(HilCia402, KillingSketchdMidStrokeLeavesEveryDriveToStopItself) {
  // The shipped 50 ms: what is measured happens after the host is gone.
  const std::string shipped = hil_config(dir, 50);
  Child sim(sim_program(), {"--iface", "vcan0", "--config", shipped, "--protocol", "cia402"});
  CHECK_TEXT(sim.wait_for("ready on vcan0", 5000), sim.output().c_str());
  Child sketchd(test::bin("sketchd"),
                {"--config", shipped, "--plan", square_plan(dir, 3), "--log", dir + "/log.csv"});
  // The plan draws for about 30 s after a 1 s approach: at 3.5 s the pen is down mid-stroke.
  sleep_ms(3500);
  LONGS_EQUAL_TEXT(128 + SIGKILL, sketchd.stop(SIGKILL), sketchd.output().c_str());
  sleep_ms(300);  // the drives' heartbeat consumers (50 ms) run out
  LONGS_EQUAL(0, sim.stop());
  for (const char* j : {"base_yaw", "shoulder", "elbow"}) {
    const Left l = left_of(sim.output(), j);
    STRCMP_EQUAL_TEXT("heartbeat loss", l.because.c_str(), sim.output().c_str());
    // Within the consumer time (50 ms) and one loop cycle (10 ms).
    CHECK_TEXT(l.after_ms >= 50.0 && l.after_ms <= 60.0, sim.output().c_str());
    std::printf("\n  kill -9: %s left Operation enabled %.1f ms after the last heartbeat", j,
                l.after_ms);
  }
}

TEST(HilCia402, ASilentDriveStopsItselfTheOthersAreStoppedAndTheExitSaysSo) {
  Child sim(sim_program(), {"--iface", "vcan0", "--config", cfg, "--protocol", "cia402", "--fault",
                            "silent,joint=shoulder,after=1500"});
  CHECK_TEXT(sim.wait_for("ready on vcan0", 5000), sim.output().c_str());
  const auto r = test::run_process(
      test::bin("sketchd"),
      {"--config", cfg, "--plan", square_plan(dir, 1), "--log", dir + "/log.csv"});
  // The host cannot confirm the silent drive off: exit 11, naming it and how it guards itself.
  LONGS_EQUAL_TEXT(11, r.exit_code, (r.out + r.err).c_str());
  STRCMP_CONTAINS("shoulder (node 2)", r.err.c_str());
  STRCMP_CONTAINS("each guards itself", r.err.c_str());
  sleep_ms(800);
  LONGS_EQUAL(0, sim.stop());
  const Left silent = left_of(sim.output(), "shoulder");
  STRCMP_EQUAL_TEXT("heartbeat loss", silent.because.c_str(), sim.output().c_str());
  CHECK_TEXT(silent.after_ms >= kLongTimeout_ms && silent.after_ms <= kLongTimeout_ms + 10,
             sim.output().c_str());
  for (const char* j : {"base_yaw", "elbow"}) {
    STRCMP_EQUAL_TEXT("controlword", left_of(sim.output(), j).because.c_str(),
                      sim.output().c_str());
  }
}

TEST(HilCia402, TheLoopbackBackendRunsItsDrivesOnVcanToo) {
  // config/cia402-loopback.yaml with its simulated drives on vcan0: their own socket and thread,
  // the backend on another socket, the real clock.
  Setup s = load_path(test::source("config/cia402-loopback.yaml"));
  auto& arm = std::get<Cia402ArmOptions>(s.backend);
  arm.bus = "vcan0";
  s.robot.loop.clock = config::ClockMode::real;
  arm.drives.reply_timeout_ns = 8'000'000;  // inside user-mode Linux, as hil_config()
  arm.drives.sdo_timeout_ns = 500'000'000;
  arm.drives.silent_cycles = 20;
  arm.drives.heartbeat_timeout_ms = kLongTimeout_ms;
  MonotonicClock clock;
  const auto owned = started(s, clock);
  Backend& be = *owned;
  CHECK(be.pacing() == Pacing::sleep);
  JointState state;
  JointCommand cmd;
  CHECK(be.read(state) != Status::fault);
  DOUBLES_EQUAL(0.8, state.position_rad[0], 2e-3);  // the sim block's initial angle
  const auto start = state.position_rad;
  Status worst = Status::ok;
  for (int k = 0; k < 200; ++k) {
    cmd.position_rad[2] = start[2] + std::min(1.0, k / 100.0) * 0.3;
    for (std::size_t i = 0; i < 2; ++i) cmd.position_rad[i] = start[i];
    worst = hal::worst(worst, be.read(state));
    worst = hal::worst(worst, be.write(cmd));
    sleep_ms(4);
  }
  CHECK_TEXT(worst != Status::fault, static_cast<Cia402Arm&>(be).drives().describe_fault().c_str());
  DOUBLES_EQUAL(start[2] + 0.3, state.position_rad[2], 0.02);
  CHECK(be.deactivate().ok());
  be.close();
}
