// sketchd drawing on the NAO backends as a user runs it: against sketch-lola-sim in its own
// process (real clock, LoLA's 12 ms), and against the DCM fake (virtual clock). Each injected
// fault must end in the defined safe state: the exit code naming the cause, stiffness 0 as
// the simulator saw it (not as the test would set it), and the log complete up to the fault.
#include <CppUTest/TestHarness.h>

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/json.hpp"
#include "support/process.hpp"
#include "support/stats.hpp"

using namespace sketchbot;
using namespace sketchbot::test;

namespace {

// A small plan: one 30 mm stroke, about 6 s with the approach and the return.
const char* kPlan =
    "version: 1\nunits: m\nframe: table\nregion_m: {x: [0.0, 0.12], y: [0.0, 0.08]}\n"
    "strokes:\n  - points: [[0.030, 0.020], [0.060, 0.020], [0.060, 0.035]]\n";

struct Run {
  std::string dir;
  std::string socket, config, plan, log, stats, sim_stats, sim_err;
};

Run prepare(const std::string& tag, const std::string& config_file, const std::string& edit_from,
            const std::string& edit_to) {
  Run r;
  r.dir = temp_dir("nao-" + tag);
  r.socket = "/tmp/sketchbot-nao-" + tag + "-" + std::to_string(::getpid());
  r.config = r.dir + "/robot.yaml";
  r.plan = r.dir + "/plan.yaml";
  r.log = r.dir + "/log.csv";
  r.stats = r.dir + "/stats.json";
  r.sim_stats = r.dir + "/sim.json";
  r.sim_err = r.dir + "/sim.err";
  std::string cfg = read_file(source(config_file));
  const std::size_t at = cfg.find(edit_from);
  CHECK_TEXT(at != std::string::npos, edit_from.c_str());
  cfg.replace(at, edit_from.size(), edit_to);
  std::ofstream(r.config) << cfg;
  // The NAO set-ups run the loop at SCHED_FIFO 50 with memory locked, as on the robot; the
  // copy keeps that where the test is root and does not lock where memory cannot be locked (a
  // sanitizer, an emulator).
  r.config = realtime_setup(r.config, r.dir);
  std::ofstream(r.plan) << kPlan;
  return r;
}

// sketch-lola-sim in the background until it leaves by itself (--once).
class Sim {
 public:
  Sim(const Run& r, const std::vector<std::string>& extra)
      // --config: the set-up's table under the pen, and the arm starting at its rest pose.
      : proc_(bin("sketch-lola-sim"), args(r, extra), r.dir + "/sim.out", r.sim_err) {
    // Up to 30 s until it says it listens on its socket, or has gone.
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
    while (proc_.started() && !proc_.exited() &&
           !(ready_ = read_file(r.sim_err).find("ready") != std::string::npos) &&
           std::chrono::steady_clock::now() < end) {
      std::this_thread::sleep_for(std::chrono::milliseconds(10));
    }
    if (!ready_) UT_PRINT(("sketch-lola-sim is not ready: " + read_file(r.sim_err)).c_str());
  }
  int wait() { return proc_.wait(); }
  /// Spawned, and it said it listens on its socket.
  [[nodiscard]] bool started() const { return ready_; }

 private:
  static std::vector<std::string> args(const Run& r, const std::vector<std::string>& extra) {
    std::vector<std::string> a = {"--socket", r.socket,  "--config", r.config,
                                  "--once",   "--stats", r.sim_stats};
    // LoLA's 12 ms packets as a robot's (SCHED_FIFO 60 where the test is root): a simulator
    // starved by other work sends them late, which sketchd rightly counts against the robot.
    const std::vector<std::string> rt = realtime_sim_args();
    a.insert(a.end(), rt.begin(), rt.end());
    a.insert(a.end(), extra.begin(), extra.end());
    return a;
  }
  Background proc_;
  bool ready_ = false;
};

// Every arm joint's stiffness, as the simulator applied it at the end, is 0.
void check_arm_limp(const std::string& sim_json) {
  for (const char* j :
       {"RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"}) {
    DOUBLES_EQUAL_TEXT(0.0, json_number(sim_json, j), 0,
                       (std::string(j) + " in " + sim_json).c_str());
  }
}

// The log holds one row per cycle the loop ran.
void check_log_complete(const Run& r) {
  const auto cycles = static_cast<double>(test::sketchd_stats(r.stats).timing.cycles);
  CHECK(cycles > 0);
  const std::string log = read_file(r.log);
  const auto rows = static_cast<double>(std::count(log.begin(), log.end(), '\n')) - 1;  // header
  DOUBLES_EQUAL(cycles, rows, 0);
}

// sketchd's command line for a run: the program first.
std::vector<std::string> sketchd_command(const Run& r) {
  std::vector<std::string> cmd = target_command(bin("sketchd"));
  for (const std::string& a : {std::string("--config"), r.config, std::string("--plan"), r.plan,
                               std::string("--log"), r.log, std::string("--stats"), r.stats}) {
    cmd.push_back(a);
  }
  return cmd;
}

ProcessResult sketchd(const Run& r, const std::vector<std::string>& extra = {}) {
  std::vector<std::string> cmd = sketchd_command(r);
  cmd.insert(cmd.end(), extra.begin(), extra.end());
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  return run_process(program, cmd);
}

const char* kSocketLine = "lola_socket: /tmp/robocup ";

// nao-v6.yaml on this run's own socket.
Run prepare_lola(const std::string& tag) {
  Run r = prepare(tag, "config/nao-v6.yaml", kSocketLine, "lola_socket: PATH ");
  std::string cfg = read_file(r.config);
  cfg.replace(cfg.find("PATH"), 4, r.socket);
  std::ofstream(r.config) << cfg;
  return r;
}

// The fastest the pen tip may touch the paper in any run, ending or faulting: the pen-down
// landings of the timed path come in at a few mm/s, and a limp fall from the lift would hit at
// more than 0.2 m/s (the Plant tests).
constexpr double kMaxStrikeMS = 0.05;

// Where the simulated pen tip ended (mm above the paper's plane; below it beside the table)
// and how fast it touched the paper at most: the safe-state table of docs/nao.md.
// `controlled`: sketchd could still move the arm, so the touch must be soft; otherwise (the
// robot cut the torque, or nobody commands it) the figure is reported, not bounded.
void check_where_it_ended(const std::string& row, const std::string& sim_json, double low_mm,
                          double high_mm, bool controlled = true) {
  const double end_mm = json_number(sim_json, "final_tip_height_m") * 1e3;
  const double strike = json_number(sim_json, "max_strike_m_s");
  UT_PRINT(("safe-state row '" + row + "': pen tip ends " + std::to_string(end_mm) +
            " mm above the paper's plane, fastest touch " + std::to_string(strike * 1e3) + " mm/s")
               .c_str());
  CHECK_TEXT(end_mm >= low_mm && end_mm <= high_mm, (row + ": " + sim_json).c_str());
  if (controlled) CHECK_TEXT(strike <= kMaxStrikeMS, (row + ": " + sim_json).c_str());
}

}  // namespace

// Three groups, each its own CTest entry so that they run side by side: the LoLA runs are
// real-time and mostly wait.
TEST_GROUP(LolaDrawProcess){};
TEST_GROUP(LolaFaultProcess){};
TEST_GROUP(NaoProcess){};

TEST(LolaDrawProcess, SketchdDrawsAgainstSketchLolaSim) {
  Run r = prepare_lola("draw");
  Sim sim(r, {});
  CHECK(sim.started());
  const ProcessResult p = sketchd(r);
  LONGS_EQUAL_TEXT(0, p.exit_code, p.err.c_str());
  CHECK(p.out.find("done after") != std::string::npos);
  CHECK(p.out.find("lola: reply latency") != std::string::npos);
  LONGS_EQUAL(0, sim.wait());
  const std::string s = read_file(r.sim_stats);
  check_arm_limp(s);
  DOUBLES_EQUAL(0, json_number(s, "garbage"), 0);
  CHECK(json_number(s, "replies") > 300);
  check_log_complete(r);
  const rt::RunStats st = test::sketchd_stats(r.stats);
  CHECK(st.deactivated);
  CHECK(st.tracking_max_mm < 3.0);
  // It ends at the rest pose: beside the body, below the table top, behind its edge.
  check_where_it_ended("the drawing's end", s, -90, -40);
  CHECK(json_number(s, "table_contacts") >= 1);  // the stroke touched the paper
}

TEST(LolaDrawProcess, IdentifyMeasuresTheServosOfABodyWhoseDelayIsNotTheSetUps) {
  // The body's servos act three ticks after their command instead of one: identify must find
  // the longer lag (its lead about two ticks, 24 ms, more than the 22 ms the one-tick body
  // wants), the gains against the arm's weight and the gears' friction, write them, keep the
  // pen off the paper, and leave the arm limp where it started.
  Run r = prepare_lola("identify");
  Sim sim(r, {"--delay-cycles", "3"});
  CHECK(sim.started());
  std::vector<std::string> cmd = target_command(bin("sketch-calibrate"));
  for (const char* a : {"identify", "--config", "", "--write", "--chirp-s", "5", "--sweep-s", "2",
                        "--max-lead", "0.072"})
    cmd.emplace_back(*a ? a : r.config.c_str());
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  const ProcessResult p = run_process(program, cmd);
  LONGS_EQUAL_TEXT(0, p.exit_code, (p.out + p.err).c_str());
  UT_PRINT(p.out.c_str());
  LONGS_EQUAL(0, sim.wait());
  const std::string written = read_file(r.config);
  const std::size_t at = written.find("command_latency_s:");
  CHECK(at != std::string::npos);
  const double lead = std::strtod(written.c_str() + at + 18, nullptr);
  CHECK_TEXT(lead > 0.036 && lead < 0.066, written.substr(at, 80).c_str());
  CHECK(written.find("friction_nm: [") != std::string::npos);
  CHECK(written.find("# MEASURED with the gains") != std::string::npos);
  const std::string s = read_file(r.sim_stats);
  check_arm_limp(s);
  DOUBLES_EQUAL(0, json_number(s, "table_contacts"), 0);  // never on the paper
}

TEST(LolaDrawProcess, ADryRunNeverTouchesTheTable) {
  // The same drawing with --dry-run, on the body with weight: the simulator's table never felt
  // the pen, and the arm still ends at rest.
  Run r = prepare_lola("dry");
  Sim sim(r, {});
  CHECK(sim.started());
  const ProcessResult p = sketchd(r, {"--dry-run"});
  LONGS_EQUAL_TEXT(0, p.exit_code, p.err.c_str());
  CHECK(p.out.find("dry run: every stroke") != std::string::npos);
  LONGS_EQUAL(0, sim.wait());
  const std::string s = read_file(r.sim_stats);
  DOUBLES_EQUAL_TEXT(0, json_number(s, "table_contacts"), 0, s.c_str());
  check_arm_limp(s);
  check_where_it_ended("the dry run's end", s, -90, -40);
}

namespace {

// Returns the simulator's stats.
std::string fault_run(const std::string& tag, const std::vector<std::string>& sim_args,
                      int exit_code, const std::string& message, bool deactivated) {
  Run r = prepare_lola(tag);
  Sim sim(r, sim_args);
  CHECK(sim.started());
  const ProcessResult p = sketchd(r);
  LONGS_EQUAL_TEXT(exit_code, p.exit_code, p.err.c_str());
  const std::string said = p.out + p.err;
  CHECK_TEXT(said.find(message) != std::string::npos, said.c_str());
  sim.wait();
  const std::string sim_json = read_file(r.sim_stats);
  check_arm_limp(sim_json);
  check_log_complete(r);
  CHECK_TEXT(test::sketchd_stats(r.stats).deactivated == deactivated, read_file(r.stats).c_str());
  return sim_json;
}

}  // namespace

TEST(LolaDrawProcess, SigtermMidStrokeEndsAtTheRestPose) {
  Run r = prepare_lola("term");
  Sim sim(r, {});
  CHECK(sim.started());
  std::vector<std::string> cmd = sketchd_command(r);
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  Background sketchd(program, cmd, r.dir + "/sketchd.out", r.dir + "/sketchd.err");
  CHECK(sketchd.started());
  // Mid-stroke: the activate ramp (1 s) and the approach by the waypoints take ~5 s; the
  // stroke follows. Stop when the log says the pen is down.
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  bool drawing = false;
  while (!drawing && !sketchd.exited() && std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    const std::string log = read_file(r.log + ".tmp");
    drawing = log.find(",draw,0,1,") != std::string::npos;
  }
  // Why not, when it was not: sketchd's and the simulator's own words.
  CHECK_TEXT(drawing, ((sketchd.exited() ? "sketchd exited (" + std::to_string(sketchd.wait()) +
                                               ") before the pen was down: "
                                         : std::string("no pen-down within 30 s: ")) +
                       read_file(r.dir + "/sketchd.out") + read_file(r.dir + "/sketchd.err") +
                       "\nsketch-lola-sim: " + read_file(r.sim_err))
                          .c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(300));
  sketchd.signal(SIGTERM);
  LONGS_EQUAL_TEXT(3, sketchd.wait(), read_file(r.dir + "/sketchd.err").c_str());  // a signal
  sim.wait();
  const std::string s = read_file(r.sim_stats);
  check_arm_limp(s);
  check_where_it_ended("SIGTERM mid-stroke", s, -90, -40);
}

TEST(LolaFaultProcess, TouchOffOverLolaFindsAPaperLowerThanConfigured) {
  // The table 4 mm lower than the set-up says, on the body with weight over LoLA: the pen comes
  // down slowly until it meets the paper, and goes back to rest.
  Run r = prepare_lola("touch");
  Sim sim(r, {"--table-offset", "-0.004"});
  CHECK(sim.started());
  std::vector<std::string> cmd = target_command(bin("sketchd"));
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  for (const std::string& a : {std::string("--config"), r.config, std::string("--touch-off"),
                               std::string("--stats"), r.stats})
    cmd.push_back(a);
  const ProcessResult p = run_process(program, cmd);
  LONGS_EQUAL_TEXT(0, p.exit_code, (p.out + p.err).c_str());
  CHECK(p.out.find("touch-off: table.drawing_height_m: -0.00") != std::string::npos);
  const rt::RunStats touch = test::sketchd_stats(r.stats);
  CHECK_TEXT(touch.touch_off && !touch.touch_off->points.empty(), read_file(r.stats).c_str());
  const double z = touch.touch_off ? touch.touch_off->points.at(0).z_m : -1e300;
  UT_PRINT(("touch-off over LoLA: " + std::to_string(z * 1e3) + " mm (truth -4 mm)").c_str());
  // Its words on a miss: LoLA's missed and stale packets, the loop's timing.
  DOUBLES_EQUAL_TEXT(-0.004, z, 0.0003, p.out.c_str());
  LONGS_EQUAL(0, sim.wait());
  const std::string s = read_file(r.sim_stats);
  check_arm_limp(s);
  check_where_it_ended("the touch-off's end", s, -90, -40);
}

TEST(LolaFaultProcess, CriticalTemperatureStopsAndRampsDown) {
  // The robot cuts the elbow's torque at status 3; sketchd cannot move the arm any more and
  // sets it down where it stands: it comes to rest on the paper, softly.
  const std::string s =
      fault_run("temp", {"--fault", "temperature,joint=RElbowRoll,status=3,from=250"}, 4,
                "RElbowRoll reached status 3", true);
  check_where_it_ended("critical temperature (elbow)", s, -2, 15, false);
}

TEST(LolaFaultProcess, ADisconnectIsAFeedbackTimeoutThenTheRampRunsOnReconnect) {
  // The supervisor's feedback timeout (3 ticks) comes before the backend's 5 missed packets.
  const std::string s = fault_run("disconnect", {"--fault", "disconnect,at=250,down_s=0.3"}, 5,
                                  "sketchd: stopped: feedback timeout", true);
  // While no client is connected the simulator goes limp (its model of LoLA without a client):
  // the arm falls before sketchd is back to set it down, onto the paper or, sliding off the
  // table's edge, down beside the body.
  check_where_it_ended("LoLA disconnect (feedback timeout)", s, -100, 15, false);
}

TEST(LolaFaultProcess, LolaFallingSilentCannotBeRampedDownAndSaysSo) {
  // No packets from packet 250 on: nothing can be commanded any more. sketchd says the
  // deactivation failed, with its own exit code (11, over the fault's 4); with the limp policy
  // the (simulated) robot drops the stiffness itself.
  const std::string s = fault_run("silent", {"--fault", "drop,from=250", "--late-policy", "limp"},
                                  11, "sketchd: stopped: feedback timeout", false);
  // Nobody can command it: LoLA's limp policy drops the arm from the lift onto the paper.
  UT_PRINT(("safe-state row 'LoLA silent, limp policy': pen tip ends " +
            std::to_string(json_number(s, "final_tip_height_m") * 1e3) + " mm, fastest touch " +
            std::to_string(json_number(s, "max_strike_m_s") * 1e3) + " mm/s")
               .c_str());
}

TEST(NaoProcess, SketchdDrawsAgainstTheDcmFake) {
  Run r = prepare("dcm", "config/nao-v5.yaml", "    link: naoqi ", "    link: fake  ");
  const ProcessResult p = sketchd(r, {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(0, p.exit_code, p.err.c_str());
  CHECK(p.out.find("dcm: ") != std::string::npos);
  check_log_complete(r);
  const rt::RunStats st = test::sketchd_stats(r.stats);
  CHECK(st.deactivated);
  CHECK(test::counter(st, "hardness_commands") >= 200);  // both ramps, step by step
}

TEST(NaoProcess, ATenMinuteDrawingHeatsTheShoulderAndSketchdWarnsBeforeStatusTwo) {
  // The bundled house twelve times over: 605 s of path, the arm held out over the table. The
  // simulated motors heat from their current alone (no injected fault): the shoulder reaches
  // status 1 late in the drawing, sketchd warns as it happens and reports the hottest joint.
  Run r = prepare("heat", "config/nao-v5.yaml", "    link: naoqi ", "    link: fake  ");
  const std::string house = read_file(source("examples/plans/house.yaml"));
  const auto at = house.find("strokes:\n");
  std::string plan = house.substr(0, at + 9);
  for (int i = 0; i < 12; ++i) plan += house.substr(at + 9);
  std::ofstream(r.plan) << plan;
  const ProcessResult p = sketchd(r, {"--clock", "virtual"});
  LONGS_EQUAL_TEXT(0, p.exit_code, p.err.c_str());
  CHECK_TEXT(
      p.err.find("warning: RShoulderPitch is at temperature status 1 (hot") != std::string::npos,
      p.err.c_str());
  const rt::RunStats st = test::sketchd_stats(r.stats);
  CHECK(st.temperature.has_value());
  const rt::TemperatureFigures t = st.temperature.value_or(rt::TemperatureFigures{});
  STRCMP_EQUAL("RShoulderPitch", t.hottest_joint.c_str());
  LONGS_EQUAL(1, t.max_status);
  const double first_hot = t.first_hot_s.value_or(-1);
  CHECK(first_hot > 120);  // it heated over minutes, not at once
  CHECK(t.max_c >= 50.0);
  // And the gravity feedforward holds the pen on its line over the whole drawing.
  CHECK(st.tracking_rms_mm < 0.5);
}

namespace {
// The height the touch-off's n-th point found the paper at (-1e300: no contact, no point).
double touch_z(const rt::RunStats& stats, int n) {
  if (!stats.touch_off || static_cast<std::size_t>(n) >= stats.touch_off->points.size()) {
    return -1e300;
  }
  const rt::TouchOffPoint& p = stats.touch_off->points[static_cast<std::size_t>(n)];
  return p.contact ? p.z_m : -1e300;
}
}  // namespace

TEST(NaoProcess, TouchOffFindsThePaperOnTheDcmFakeAndWritesTheHeight) {
  // The DCM fake's table 2.5 mm above where the set-up says: the touch-off finds it at two
  // points, and --write puts the mean into the set-up file, every other line as it was.
  Run r = prepare("touch", "config/nao-v5.yaml", "    link: naoqi ",
                  "    fake: {table_offset_m: 0.0025}\n    link: fake  ");
  const std::string before = read_file(r.config);
  std::vector<std::string> cmd = target_command(bin("sketchd"));
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  for (const std::string& a :
       {std::string("--config"), r.config, std::string("--touch-off"), std::string("--at"),
        std::string("0.03,0.03"), std::string("--at"), std::string("0.09,0.05"),
        std::string("--write"), std::string("--clock"), std::string("virtual"),
        std::string("--stats"), r.stats, std::string("--log"), r.stats + ".csv"}) {
    cmd.push_back(a);
  }
  const ProcessResult p = run_process(program, cmd);
  LONGS_EQUAL_TEXT(0, p.exit_code, (p.out + p.err).c_str());
  const rt::RunStats st = test::sketchd_stats(r.stats);
  double lowest_found = 1e300;
  for (int k = 0; k < 2; ++k) {
    const double z = touch_z(st, k);
    UT_PRINT(("touch-off on the DCM fake, point " + std::to_string(k + 1) + ": " +
              std::to_string(z * 1e3) + " mm (truth 2.5 mm)")
                 .c_str());
    DOUBLES_EQUAL_TEXT(0.0025, z, 0.0003, read_file(r.stats).c_str());
    lowest_found = std::min(lowest_found, z);
  }
  // How far it pressed: the reference's and the measured tip's lowest points in the descents,
  // below the paper it found. The contact test needs 0.4 mm of lag for 3 cycles of its 0.1 s
  // mean: the reference goes on down meanwhile, the pen stays on the paper.
  {
    std::istringstream in(read_file(r.stats + ".csv"));
    std::string line;
    std::getline(in, line);
    std::vector<std::string> head;
    for (std::stringstream h(line); std::getline(h, line, ',');) head.push_back(line);
    const auto col = [&](const char* name) {
      return static_cast<std::size_t>(std::find(head.begin(), head.end(), name) - head.begin());
    };
    const std::size_t phase = col("phase"), ref_z = col("ref_z_m"), meas_z = col("meas_z_m");
    double ref_low = 1e300, meas_low = 1e300;
    while (std::getline(in, line)) {
      std::vector<std::string> f;
      for (std::stringstream c(line); std::getline(c, line, ',');) f.push_back(line);
      if (f.size() <= std::max(ref_z, meas_z) || f[phase] != "probe") continue;
      ref_low = std::min(ref_low, std::stod(f[ref_z]));
      meas_low = std::min(meas_low, std::stod(f[meas_z]));
    }
    const double ref_depth = lowest_found - ref_low, meas_depth = lowest_found - meas_low;
    UT_PRINT(("touch-off press: the reference " + std::to_string(ref_depth * 1e3) +
              " mm, the pen " + std::to_string(meas_depth * 1e3) + " mm below the paper found")
                 .c_str());
    // On the virtual clock (the same every run): 0.96 mm and 0.53 mm.
    CHECK(ref_depth < 1.0e-3);
    CHECK(meas_depth < 0.6e-3);
  }
  const std::string after = read_file(r.config);
  const std::size_t line = before.find("  drawing_height_m: 0.0\n");
  CHECK(line != std::string::npos);
  const std::size_t line_end = after.find('\n', line);
  const double written = std::strtod(after.c_str() + line + 20, nullptr);
  DOUBLES_EQUAL(0.0025, written, 0.0003);
  // Everything else as it was.
  STRCMP_EQUAL(before.substr(0, line).c_str(), after.substr(0, line).c_str());
  STRCMP_EQUAL(before.substr(before.find('\n', line)).c_str(), after.substr(line_end).c_str());
}

TEST(NaoProcess, TheNaoqiLinkIsRefusedOutsideNaoqi) {
  Run r = prepare("naoqi", "config/nao-v5.yaml", "loop:\n", "loop:\n");
  std::ofstream(r.plan) << kPlan;
  std::vector<std::string> full = target_command(bin("sketchd"));
  const std::string program = full.front();
  full.erase(full.begin());
  for (const std::string& a : {std::string("--config"), r.config, std::string("--plan"), r.plan}) {
    full.push_back(a);
  }
  const ProcessResult p = run_process(program, full);
  LONGS_EQUAL(1, p.exit_code);
  CHECK_TEXT(p.err.find("no NAOqi DCM in this process") != std::string::npos, p.err.c_str());
}

TEST(LolaDrawProcess, TheHeadButtonPausesAndGoesOnAndAHeldChestButtonStops) {
  // The robot's own button, pressed by sketch-lola-sim in LoLA's Touch array (seconds from
  // its first packet to sketchd): the front head sensor at 8 s pauses the drawing, at 10.5 s
  // it goes on; the chest button held from 13 s for 2.5 s is the controlled stop (the pen is
  // down from 2.4 s, the drawing would end near 20 s).
  Run r = prepare_lola("button");
  std::ofstream(r.plan) << "version: 1\nunits: m\nframe: table\n"
                           "strokes:\n  - points: [[0.020, 0.020], [0.100, 0.020], [0.100, "
                           "0.070], [0.020, 0.070], [0.020, 0.030], [0.090, 0.030]]\n";
  Sim sim(r, {"--press", "head-front@8", "--press", "head-front@10.5", "--press", "chest@13:2.5"});
  CHECK(sim.started());
  const ProcessResult p = sketchd(r);
  const std::string why = p.out + p.err + "\nsketch-lola-sim: " + read_file(r.sim_err);
  LONGS_EQUAL_TEXT(3, p.exit_code, why.c_str());
  STRCMP_CONTAINS("the robot's button: pause", p.err.c_str());
  STRCMP_CONTAINS("the robot's button: go on", p.err.c_str());
  STRCMP_CONTAINS("the robot's button held 2 s: controlled stop", p.err.c_str());
  STRCMP_CONTAINS("stopped by the robot's button (a long press)", p.err.c_str());
  sim.wait();
  const rt::RunStats st = test::sketchd_stats(r.stats);
  CHECK(st.progress.has_value());
  if (st.progress) {
    LONGS_EQUAL(1, st.progress->pauses);
    CHECK_FALSE(st.progress->finished);
  }
  // The log: the pause between the two presses, drawing after it, then the stop's lift.
  const std::string log = read_file(r.log);
  const std::size_t pause = log.find(",pause,"), lift = log.find(",stop-lift,");
  CHECK(pause != std::string::npos && lift != std::string::npos && pause < lift);
  CHECK(log.find(",draw,0,1,", pause) < lift);
  const std::string s = read_file(r.sim_stats);
  check_arm_limp(s);
  check_where_it_ended("the chest button held", s, -90, -40);
  check_log_complete(r);
}
