// The fault matrix (docs/reliability.md): each fault injected through a simulator's own fault
// options into the real sketchd process, and four things checked of every run:
//   1. the exit code;
//   2. the safe state within a bounded number of cycles (from the fault's onset to its
//      detection, and from the detection to the last cycle);
//   3. stiffness off as the simulator itself reports it (the loopback simulator's per-joint
//      motor mode, the mock's own energised flag), not as the test would set it;
//   4. a log with every cycle up to the end: cycle numbers 0..n-1 without a gap, as many rows
//      as the stats count, and the last row finished.
// LoLA's disconnect and silence run against sketch-lola-sim in nao_process_test.cpp; an IK
// failure mid-path cannot pass sketchd's preflight, so it runs through the loop here.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/motion/log_format.hpp"
#include "sketchbot/rt/loop.hpp"
#include "support/process.hpp"
#include "support/stats.hpp"

using namespace sketchbot;
using namespace sketchbot::test;

namespace {

struct Row {
  std::uint64_t cycle = 0;
  motion::Phase phase = motion::Phase::approach;
  motion::LinkStatus status = motion::LinkStatus::ok;
};

struct Outcome {
  ProcessResult p;
  std::string stats;  ///< sketchd's --stats as written ("" when it wrote none)...
  rt::RunStats run;   ///< ...and as read (every stats file must parse)
  std::vector<Row> rows;
  bool has_log = false;
};

// loopback.yaml with its backend block replaced.
std::string config_with_backend(const std::string& dir, const std::string& backend_yaml) {
  std::string text = read_file(source("config/loopback.yaml"));
  const auto from = text.find("\nbackend:");
  const auto to = text.find("\ntool:");
  text.replace(from, to - from, "\nbackend:\n" + backend_yaml);
  const std::string path = dir + "/robot.yaml";
  std::ofstream(path) << text;
  return path;
}

std::string loopback_with_fault(const std::string& dir, const std::string& fault) {
  return config_with_backend(dir,
                             "  type: loopback\n  bus: inprocess\n  silent_cycles: 5\n"
                             "  reply_timeout_s: 0.0015\n  sim_faults:\n    - " +
                                 fault + "\n");
}

// config/cia402-loopback.yaml with one simulated drive fault.
std::string cia402_with_fault(const std::string& dir, const std::string& fault) {
  std::string text = read_file(source("config/cia402-loopback.yaml"));
  const std::string key = "  sim_substep_s: 0.0005\n";
  const auto at = text.find(key);
  if (at == std::string::npos) FAIL("cia402-loopback.yaml has no sim_substep_s line");
  text.insert(at + key.size(), "  sim_faults:\n    - " + fault + "\n");
  const std::string path = dir + "/cia402.yaml";
  std::ofstream(path) << text;
  return path;
}

Outcome read_outcome(const std::string& dir, Outcome& o);

Outcome run_sketchd(const std::string& dir, const std::string& cfg, std::vector<std::string> extra,
                    const std::string& plan = source("examples/plans/house.yaml"),
                    const std::string& signal_after_s = "", const std::string& sig = "TERM") {
  // On the real clock the loop runs as on a robot where it may (realtime_setup): a loaded
  // machine starved it for over 50 ms in a CI run, and the simulated CiA 402 drives, missing
  // the host's heartbeat, stopped themselves (exit 4 for SIGTERM's 3): right for the drives,
  // wrong for the test.
  const bool real = std::find(extra.begin(), extra.end(), "real") != extra.end();
  const std::string setup = real ? realtime_setup(cfg, dir) : cfg;
  std::vector<std::string> args = {"--config",       setup,     "--plan",       plan, "--log",
                                   dir + "/log.csv", "--stats", dir + "/s.json"};
  for (auto& e : extra) args.push_back(e);
  Outcome o;
  if (signal_after_s.empty()) {
    o.p = run_process(bin("sketchd"), args);
  } else {
    std::vector<std::string> t = {"--preserve-status", "-s", sig, signal_after_s};
    for (const std::string& w : target_command(bin("sketchd"))) t.push_back(w);
    for (auto& a : args) t.push_back(a);
    o.p = run_process("/usr/bin/timeout", t);
  }
  return read_outcome(dir, o);
}

Outcome read_outcome(const std::string& dir, Outcome& o) {
  if (std::filesystem::exists(dir + "/s.json")) {
    o.stats = read_file(dir + "/s.json");
    o.run = test::sketchd_stats(dir + "/s.json");
  }
  o.has_log = std::filesystem::exists(dir + "/log.csv");
  if (!o.has_log) return o;
  std::istringstream in(read_file(dir + "/log.csv"));
  std::string line;
  std::getline(in, line);
  config::Diagnostics d("log.csv");
  motion::LogLayout layout;
  if (!motion::parse_log_header(line, layout, d)) FAIL(d.format_all().c_str());
  int n = 1;
  while (std::getline(in, line)) {
    motion::LogRecord r;
    if (!motion::parse_log_row(layout, line, ++n, r, d)) FAIL(d.format_all().c_str());
    o.rows.push_back({r.cycle, r.phase, r.status});
  }
  return o;
}

// sketchd drawing the house on the loopback arm on the real clock, 2.5 s in (mid-stroke) handed
// to `act` to signal it, then waited for, and its outcome.
Outcome run_signalled(const std::string& dir, const std::function<void(Background&)>& act) {
  Outcome o;
  {
    Background run(bin("sketchd"),
                   {"--config", realtime_setup(source("config/loopback.yaml"), dir), "--plan",
                    source("examples/plans/house.yaml"), "--log", dir + "/log.csv", "--stats",
                    dir + "/s.json", "--clock", "real"},
                   dir + "/out.txt", dir + "/err.txt");
    CHECK(run.started());
    std::this_thread::sleep_for(std::chrono::milliseconds(2500));
    act(run);
    o.p.exit_code = run.wait();
  }
  o.p.out = read_file(dir + "/out.txt");
  o.p.err = read_file(dir + "/err.txt");
  return read_outcome(dir, o);
}

// 4. Every cycle logged, as many as the stats count, ending finished.
void check_log_complete(const Outcome& o) {
  CHECK_TEXT(o.has_log, o.p.err.c_str());
  CHECK(!o.rows.empty());
  for (std::size_t i = 0; i < o.rows.size(); ++i) {
    if (o.rows[i].cycle != i) FAIL(("log gap at row " + std::to_string(i)).c_str());
  }
  CHECK_TEXT(!o.stats.empty(), "no stats");
  LONGS_EQUAL(o.rows.size(), o.run.timing.cycles);
  LONGS_EQUAL(0, o.run.log_dropped);
  CHECK(o.rows.back().phase == motion::Phase::finished);
}

// The first cycle at or after `from` that shows the supervisor acting: a stop phase, or the
// backend's status other than ok.
std::uint64_t detection(const Outcome& o, std::uint64_t from) {
  for (const Row& r : o.rows) {
    if (r.cycle < from) continue;
    if (r.status != motion::LinkStatus::ok || r.phase == motion::Phase::stop_lift ||
        r.phase == motion::Phase::stop_hold || r.phase == motion::Phase::finished)
      return r.cycle;
  }
  FAIL("the fault was never acted on");
  return 0;
}

// 2. Detected within `detect` cycles of the onset, safe (finished) within `settle` more.
void check_bounded(const Outcome& o, std::uint64_t onset, std::uint64_t detect,
                   std::uint64_t settle) {
  const std::uint64_t d = detection(o, onset > 3 ? onset - 3 : 0);
  const std::uint64_t end = o.rows.back().cycle;
  CHECK_TEXT(d <= onset + detect,
             ("detected at " + std::to_string(d) + ", onset " + std::to_string(onset)).c_str());
  CHECK_TEXT(end - d <= settle,
             ("safe " + std::to_string(end - d) + " cycles after detection").c_str());
}

// 3. The simulator's side: every actuator out of motor mode, except `still_on` (a joint that
// can no longer hear the command).
void check_motors_off(const Outcome& o, const std::string& still_on = "") {
  for (const char* j :
       {"RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"}) {
    const double on = test::counter(o.run, std::string("sim.") + j + ".motor_on");
    CHECK_TEXT(!std::isnan(on), o.stats.c_str());
    DOUBLES_EQUAL_TEXT(j == still_on ? 1.0 : 0.0, on, 0, j);
  }
}

// 3. for CiA 402 drives: each simulated drive itself says it is out of Operation enabled.
void check_drives_off(const Outcome& o) {
  for (const char* j : {"base_yaw", "shoulder", "elbow"}) {
    const double on = test::counter(o.run, std::string("sim.") + j + ".enabled");
    CHECK_TEXT(!std::isnan(on), o.stats.c_str());
    DOUBLES_EQUAL_TEXT(0.0, on, 0, j);
  }
}

}  // namespace

TEST_GROUP(FaultMatrix) {
  std::string dir;
  void setup() override {
    dir = temp_dir("faults");
  }
  void teardown() override {
    std::filesystem::remove_all(dir);
  }
};

// Loopback faults start at a joint's Nth frame: activate sends one, then one command a cycle,
// so frame N arrives in cycle N - 2 (the onsets below).
struct LoopbackFault {
  const char* fault;  ///< one backend.sim_faults entry
  int exit_code;
  const char* says;  ///< in sketchd's output
  std::uint64_t onset, detect, settle;
  const char* still_on = "";  ///< the joint the simulator says is still in motor mode
};

// sketchd on the loopback backend with the fault, and the four checks.
void expect(const std::string& dir, const LoopbackFault& f) {
  const Outcome o = run_sketchd(dir, loopback_with_fault(dir, f.fault), {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(f.exit_code, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS(f.says, (o.p.out + o.p.err).c_str());
  CHECK_TEXT(!o.stats.empty(), "no stats");
  LONGS_EQUAL(f.exit_code, o.run.exit_code);
  check_bounded(o, f.onset, f.detect, f.settle);
  if (std::string(f.still_on) == "*") {
    for (const char* j : {"RShoulderPitch", "RElbowRoll"})
      DOUBLES_EQUAL(1.0, test::counter(o.run, std::string("sim.") + j + ".motor_on"), 0);
  } else {
    check_motors_off(o, f.still_on);
  }
  check_log_complete(o);
}

TEST(FaultMatrix, SilentJoint) {
  // Feedback timeout after 3 degraded cycles, at once; the silent actuator cannot confirm it
  // left motor mode: exit 11, and the simulator says it is still on.
  expect(dir, {"{kind: silent, joint: RElbowRoll, after_frames: 1202}", 11,
               "sketchd: stopped: feedback timeout (RElbowRoll)", 1200, 2, 3, "RElbowRoll"});
}

TEST(FaultMatrix, StuckEncoder) {
  // The error grows with the reference's motion (0.15 rad must build up): detected within
  // 4 s (2.8 s here), then the controlled stop (lift 0.5 s + hold 0.5 s).
  expect(dir, {"{kind: stuck_encoder, joint: RElbowRoll, after_frames: 1202}", 8,
               "sketchd: stopped: tracking error (RElbowRoll)", 1200, 400, 102});
}

TEST(FaultMatrix, NanReply) {
  // The firmware sends zeros for NaN: a saturated reply, the backend's fault, at once.
  expect(
      dir,
      {"{kind: nan, joint: RElbowYaw, after_frames: 1202}", 4,
       "backend: RElbowYaw (CAN id 0x003): reply position or velocity at the end of its code range",
       1200, 2, 1});
}

TEST(FaultMatrix, LateReplies) {
  // Every reply misses its slot: degraded, and the feedback timeout after 3 cycles. Its late
  // answer to 'exit motor mode' misses deactivate's window too: the simulator's actuator is off,
  // but the host could not confirm it (exit 11).
  expect(dir, {"{kind: late, joint: RShoulderRoll, after_frames: 1202, delay_s: 0.02}", 11,
               "sketchd: stopped: feedback timeout (RShoulderRoll)", 1200, 2, 3});
}

TEST(FaultMatrix, BusOff) {
  // The controller leaves the bus and does not come back: the backend's fault at once, and no
  // actuator hears 'exit motor mode' (exit 11: the simulator's actuators stay in motor mode; on
  // real actuators their CAN timeout has to take over). The simulator counts the frames it
  // receives, 5 commands a cycle: 6000 is cycle 1198.
  expect(dir, {"{kind: bus_off, after_frames: 6000}", 11, "bus-off", 1198, 2, 1, "*"});
}

TEST(FaultMatrix, GarbageFrames) {
  // Unparseable replies are counted and dropped: the joint has no reply, degraded, the
  // feedback timeout names it. Its actuator still takes 'exit motor mode' (the simulator says
  // it is off), but its answer is garbage too: unconfirmed, exit 11.
  expect(dir, {"{kind: garbage, joint: RWristYaw, after_frames: 1202}", 11,
               "sketchd: stopped: feedback timeout (RWristYaw)", 1200, 2, 3});
}

TEST(FaultMatrix, JointLimitBreach) {
  // A slipped encoder reports the elbow 3 rad off: beyond its limit at once, a controlled stop.
  expect(dir, {"{kind: encoder_offset, joint: RElbowRoll, after_frames: 1202, offset_rad: 3.0}", 7,
               "sketchd: stopped: joint limit (RElbowRoll)", 1200, 2, 102});
}

TEST(FaultMatrix, SigtermMidStroke) {
  // As in sketchd_process_test.cpp: signal delivery to a static i686 process under qemu-i386
  // is an emulator artefact (docs/cross.md); skipped there, said so.
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Outcome o = run_sketchd(dir, source("config/loopback.yaml"), {"--clock", "real"},
                                source("examples/plans/house.yaml"), "3");
  LONGS_EQUAL_TEXT(3, o.p.exit_code, o.p.err.c_str());
  // The signal came at about 3 s (300 cycles): lift, hold, finish.
  check_bounded(o, 280, 40, 102);
  check_motors_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, SighupAndSigquitMidStrokeAreTheSameControlledStop) {
  // A dropped ssh link (SIGHUP) or Ctrl-\ (SIGQUIT): before, SIGHUP killed sketchd (exit 129,
  // no deactivation, no stats, on a NAO the limp fall).
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  for (const char* sig : {"HUP", "QUIT"}) {
    const Outcome o = run_sketchd(dir, source("config/loopback.yaml"), {"--clock", "real"},
                                  source("examples/plans/house.yaml"), "3", sig);
    LONGS_EQUAL_TEXT(3, o.p.exit_code, (std::string(sig) + ": " + o.p.err).c_str());
    STRCMP_CONTAINS("stopped by a signal", o.p.out.c_str());
    check_bounded(o, 280, 40, 102);
    check_motors_off(o);
    check_log_complete(o);
    LONGS_EQUAL(3, o.run.exit_code);
  }
}

TEST(FaultMatrix, AFreezeIsCaughtOnResumptionNotCountedAsOneOverrun) {
  // SIGSTOP for 1 s mid-stroke (a debugger, a stopped job), then SIGCONT: the arm held its
  // last command all that time. Before, the loop counted one overrun and drew on; now the
  // first cycle after it starts the controlled stop (exit 9, the freeze named).
  if (skip_under_emulator("", "SIGSTOP reaches the emulator, not the program")) return;
  const Outcome o = run_signalled(dir, [](Background& run) {
    run.signal(SIGSTOP);
    std::this_thread::sleep_for(std::chrono::milliseconds(1000));
    run.signal(SIGCONT);
  });
  LONGS_EQUAL_TEXT(9, o.p.exit_code, (o.p.out + o.p.err).c_str());
  STRCMP_CONTAINS("the loop froze for", o.p.out.c_str());
  // The stop's lift, hold and finish after the freeze: within 102 cycles of the first row of
  // the stop.
  std::uint64_t first_stop = 0;
  for (const Row& r : o.rows) {
    if (r.phase == motion::Phase::stop_lift || r.phase == motion::Phase::stop_hold) {
      first_stop = r.cycle;
      break;
    }
  }
  CHECK(first_stop > 100);
  CHECK(o.rows.back().cycle - first_stop <= 102);
  check_motors_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, JobControlSignalsNeitherStopNorFreezeTheArm) {
  // Ctrl-Z (SIGTSTP) is a pause, not a job-control stop that would leave the arm holding its
  // last command; SIGTTIN, SIGTTOU and SIGPIPE are ignored. Before, SIGTSTP stopped the process
  // and SIGPIPE killed it (exit 141).
  if (skip_under_emulator("", "job-control signals reach the emulator")) return;
  const Outcome o = run_signalled(dir, [](Background& run) {
    for (const int sig : {SIGPIPE, SIGTTIN, SIGTTOU, SIGTSTP}) run.signal(sig);
    std::this_thread::sleep_for(std::chrono::milliseconds(1500));
    CHECK(!run.exited());
    run.signal(SIGTERM);
  });
  LONGS_EQUAL_TEXT(3, o.p.exit_code, (o.p.out + o.p.err).c_str());
  bool paused = false;
  for (const Row& r : o.rows) paused = paused || r.phase == motion::Phase::pause;
  CHECK_TEXT(paused, "SIGTSTP did not pause the drawing");
  CHECK_TEXT(o.run.progress.has_value(), o.stats.c_str());
  LONGS_EQUAL(1, o.run.progress ? o.run.progress->pauses : -1);
  check_motors_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, AStartUpRefusedAfterActivateLeavesNoLog) {
  // A CiA 402 drive in Fault (fault_reset: never) ends the start-up in activate(): the log,
  // opened before activate(), is removed, nothing half-written is left, and every drive is off.
  const Outcome o =
      run_sketchd(dir, cia402_with_fault(dir, "{kind: boot_in_fault, joint: elbow, code: 0x2310}"),
                  {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(1, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS(
      "elbow (node 3) is in Fault (error code 0x603F: continuous over-current (0x2310))",
      o.p.err.c_str());
  CHECK(!o.has_log);
  CHECK(!std::filesystem::exists(dir + "/log.csv.tmp"));
  CHECK(o.stats.empty());
}

TEST(FaultMatrix, OverrunBurst) {
  const Outcome o = run_sketchd(
      dir,
      config_with_backend(dir,
                          "  type: mock\n  mock: {write_delay_s: 0.03, delay_from_cycle: "
                          "200, delay_cycles: 40}\n"),
      {"--clock", "real"});
  // Each slow cycle misses slots; the bucket (fault_after 5 in 100) trips within a few.
  LONGS_EQUAL_TEXT(9, o.p.exit_code, o.p.err.c_str());
  check_bounded(o, 200, 8, 102);
  DOUBLES_EQUAL(0, test::counter(o.run, "mock.energised"), 0);
  check_log_complete(o);
}

TEST(FaultMatrix, FailingWrite) {
  const Outcome o = run_sketchd(
      dir, config_with_backend(dir, "  type: mock\n  mock: {write_fault_at_cycle: 300}\n"),
      {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(4, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS("write fault injected", o.p.out.c_str());
  // Write 300 failed; cycle 301 acted on it.
  check_bounded(o, 300, 1, 1);
  DOUBLES_EQUAL(0, test::counter(o.run, "mock.energised"), 0);
  check_log_complete(o);
}

TEST(FaultMatrix, APlanPointOutOfReachMovesNothing) {
  const std::string plan = dir + "/far.yaml";
  std::ofstream(plan) << "version: 1\nunits: m\nframe: table\nstrokes:\n"
                         "  - points: [[0.02, 0.02], [0.9, 0.02]]\n";
  const Outcome o = run_sketchd(dir, source("config/loopback.yaml"), {"--clock", "virtual"}, plan);
  // The preflight refuses before the backend exists: nothing was energised, nothing written.
  LONGS_EQUAL(1, o.p.exit_code);
  STRCMP_CONTAINS("preflight failed", o.p.err.c_str());
  STRCMP_CONTAINS("far.yaml:5:", o.p.err.c_str());
  CHECK(!o.has_log);
  CHECK(o.stats.empty());
}

TEST(FaultMatrix, AnIkFailureMidPathStopsUnderControl) {
  // The preflight refuses any plan whose path leaves the reachable space, so through sketchd
  // this cannot happen. Here the path is built without it and run by the real loop on the
  // loopback backend: the point out of reach is an IK failure, a controlled stop, exit 10.
  hal::backends::Setup setup = loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  const motion::PathGeometry g = *motion::path_geometry(cfg);
  // A square, a stroke that runs out to 0.9 m and back, the square again.
  motion::Plan plan = test::squares(1);
  const motion::Stroke square = plan.strokes.front();
  motion::Stroke far = square;
  far.closed = false;
  far.points_m = {{0.05, 0.05}, {0.9, 0.05}, {0.05, 0.06}};
  plan.strokes.push_back(far);
  plan.strokes.push_back(square);
  const motion::TimedPath path = *motion::TimedPath::build(plan, cfg.motion, g);
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  CHECK(backend->configure().ok());
  CHECK(backend->activate().ok());
  hal::JointState s;
  (void)backend->read(s);
  const rt::ControllerModel model = controller_model(cfg);
  rt::Controller ctl(model, g, path, backend->command_interface());
  CHECK(ctl.start(s).ok());
  core::SpscRing<motion::LogRecord> ring(1 << 15);
  rt::LoopTiming timing;
  std::atomic<bool> stop{false};
  const rt::LoopResult r = rt::run_loop({}, *backend, clock, ctl, timing, &ring, stop);
  CHECK(ctl.reason() == rt::StopReason::ik_failure);
  LONGS_EQUAL(10, rt::exit_code(ctl.reason()));
  CHECK(backend->deactivate().ok());
  auto& sim = static_cast<hal::loopback::LoopbackBackend&>(*backend).simulator();
  for (std::size_t i = 0; i < sim.joint_count(); ++i) CHECK(!sim.motor_mode(i));
  motion::LogRecord rec;
  std::uint64_t n = 0, stop_rows = 0;
  while (ring.pop(rec)) {
    LONGS_EQUAL(n, rec.cycle);
    ++n;
    if (rec.phase == motion::Phase::stop_lift || rec.phase == motion::Phase::stop_hold) ++stop_rows;
  }
  LONGS_EQUAL(r.cycles, n);
  CHECK(stop_rows > 0 && stop_rows <= 102);
}

// CiA 402 drives (config/cia402-loopback.yaml). Their faults start at the simulator's Nth
// received frame: frame 3000 arrives in cycle 608 of house.yaml (about 4.5 frames a cycle after
// configure()'s SDO traffic).
TEST(FaultMatrix, Cia402Emergency) {
  // The drive's EMCY is the backend's fault in the same cycle, naming joint and code; the
  // faulted drive is reset to Switch on disabled and the others are walked there: confirmed.
  const Outcome o = run_sketchd(
      dir, cia402_with_fault(dir, "{kind: emcy, joint: elbow, after_frames: 3000, code: 0x4310}"),
      {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(4, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS("elbow (node 3): EMCY excess temperature of the drive (0x4310)", o.p.out.c_str());
  check_bounded(o, 608, 2, 1);
  check_drives_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, Cia402FollowingError) {
  // A jammed elbow: the drive's own following-error check (0x6065 = 0.1 rad for 0x6066 =
  // 20 ms) faults it once the reference has moved 0.1 rad away.
  const Outcome o =
      run_sketchd(dir, cia402_with_fault(dir, "{kind: blocked, joint: elbow, after_frames: 3000}"),
                  {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(4, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS("elbow (node 3): EMCY following error (0x8611)", o.p.out.c_str());
  check_bounded(o, 608, 300, 1);
  check_drives_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, Cia402SilentDrive) {
  // The supervisor's feedback timeout (3 cycles) names the drive; the others are walked off and
  // confirmed; the silent one cannot be (exit 11) but stops itself on losing the host's
  // heartbeat (the simulator says so).
  const Outcome o = run_sketchd(
      dir, cia402_with_fault(dir, "{kind: silent, joint: shoulder, after_frames: 3000}"),
      {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(11, o.p.exit_code, o.p.err.c_str());
  STRCMP_CONTAINS("sketchd: stopped: feedback timeout (shoulder)", o.p.err.c_str());
  STRCMP_CONTAINS("each guards itself", o.p.err.c_str());
  check_bounded(o, 608, 2, 3);
  check_drives_off(o);
  check_log_complete(o);
}

TEST(FaultMatrix, Cia402SigtermMidStroke) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Outcome o = run_sketchd(dir, source("config/cia402-loopback.yaml"), {"--clock", "real"},
                                source("examples/plans/house.yaml"), "3");
  LONGS_EQUAL_TEXT(3, o.p.exit_code, o.p.err.c_str());
  check_bounded(o, 280, 40, 102);
  check_drives_off(o);
  check_log_complete(o);
}
