// The sketchd process, run as users run it.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <vector>

#include "support/process.hpp"

using namespace sketchbot::test;

TEST_GROUP(SketchdProcess){};

TEST(SketchdProcess, CheckOfTheShippedConfigPrintsOneSummaryLine) {
  const auto r =
      run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--check"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS(
      "nao-right-arm-loopback, arm nao_right_arm_reduced, 5 joints (3 driven, 2 held), "
      "backend loopback (inprocess), loop 100 Hz (virtual clock), table 120 x 80 mm",
      r.out.c_str());
  LONGS_EQUAL(1, std::count(r.out.begin(), r.out.end(), '\n'));
  STRCMP_EQUAL("", r.err.c_str());
}

TEST(SketchdProcess, BrokenConfigGivesFileLineColumnAndExitsNonZero) {
  // broken.yaml: the shipped config with one mistake.
  std::string text = read_file(source("config/loopback.yaml"));
  const auto pos = text.find("period_s: 0.01");
  CHECK(pos != std::string::npos);
  text.replace(pos, 14, "period_s: ten-ms");
  const int line = 1 + static_cast<int>(std::count(text.begin(), text.begin() + pos, '\n'));
  const std::string dir = temp_dir("broken");
  const std::string broken = dir + "/broken.yaml";
  std::ofstream(broken) << text;
  const auto r = run_process(bin("sketchd"), {"--config", broken, "--check"});
  std::filesystem::remove_all(dir);
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_EQUAL("", r.out.c_str());
  const std::string want =
      broken + ":" + std::to_string(line) + ":13: loop.period_s: expected a number, got 'ten-ms'\n";
  STRCMP_EQUAL(want.c_str(), r.err.c_str());
}

TEST(SketchdProcess, MissingConfigFile) {
  const auto r = run_process(bin("sketchd"), {"--config", "/nonexistent.yaml", "--check"});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_EQUAL("/nonexistent.yaml: cannot open: No such file or directory\n", r.err.c_str());
}

TEST(SketchdProcess, UsageErrorsExitWithTwo) {
  auto r = run_process(bin("sketchd"), {"--check"});
  LONGS_EQUAL(2, r.exit_code);
  STRCMP_EQUAL("sketchd: --config FILE is required\n", r.err.c_str());
  r = run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--frobnicate"});
  LONGS_EQUAL(2, r.exit_code);
  STRCMP_EQUAL("sketchd: unknown option --frobnicate (see --help)\n", r.err.c_str());
}

TEST(SketchdProcess, HelpExitsZero) {
  const auto r = run_process(bin("sketchd"), {"--help"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("usage: sketchd --config FILE", r.out.c_str());
}

namespace {
// Columns of a CSV header line, by name.
int column(const std::string& header, const std::string& name) {
  int i = 0;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = header.find(',', start);
    if (header.substr(start, comma - start) == name) return i;
    if (comma == std::string::npos) return -1;
    start = comma + 1;
    ++i;
  }
}
std::vector<std::string> split(const std::string& line) {
  std::vector<std::string> out;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = line.find(',', start);
    out.push_back(line.substr(start, comma - start));
    if (comma == std::string::npos) return out;
    start = comma + 1;
  }
}
}  // namespace

TEST(SketchdProcess, DrawsTheBundledPlanOnTheLoopbackArmWithinHalfAMillimetre) {
  const std::string dir = temp_dir("sketchd-draw");
  const auto r =
      run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan",
                                   source("examples/plans/house.yaml"), "--log",
                                   dir + "/out/log.csv", "--stats", dir + "/out/stats.json"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("preflight ok", r.out.c_str());
  STRCMP_CONTAINS("sketchd: done after", r.out.c_str());
  STRCMP_EQUAL("", r.err.c_str());  // not a terminal: no progress line
  // The log, read independently of sketchd's own figures.
  std::istringstream log(read_file(dir + "/out/log.csv"));
  std::string header;
  std::getline(log, header);
  const int pen = column(header, "pen_down");
  const int rx = column(header, "ref_x_m");
  const int mx = column(header, "meas_x_m");
  CHECK(pen >= 0 && rx >= 0 && mx >= 0);
  CHECK(column(header, "q_ref_RElbowRoll") >= 0);
  std::string line;
  double sum = 0;
  int n = 0, lines = 0;
  while (std::getline(log, line)) {
    ++lines;
    const auto f = split(line);
    if (f[static_cast<std::size_t>(pen)] != "1") continue;
    double sq = 0;
    for (int k = 0; k < 3; ++k) {
      const double d = std::stod(f[static_cast<std::size_t>(rx + k)]) -
                       std::stod(f[static_cast<std::size_t>(mx + k)]);
      sq += d * d;
    }
    sum += sq;
    ++n;
  }
  CHECK(lines > 5000);
  CHECK(n > 2000);
  const double rms_mm = std::sqrt(sum / n) * 1e3;
  CHECK_TEXT(rms_mm <= 0.5, std::to_string(rms_mm).c_str());
  STRCMP_CONTAINS("\"compute\": {\"count\": ", read_file(dir + "/out/stats.json").c_str());
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, CheckWithAPlanRunsThePreflightOnly) {
  const auto r = run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan",
                                              source("examples/plans/house.yaml"), "--check"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("20 strokes, 91 points", r.out.c_str());
  LONGS_EQUAL(1, std::count(r.out.begin(), r.out.end(), '\n'));
}

TEST(SketchdProcess, AnUnreachablePlanFailsPreflightAndNothingMoves) {
  const std::string dir = temp_dir("sketchd-far");
  std::ofstream(dir + "/far.yaml") << "version: 1\nunits: m\nframe: table\nstrokes:\n"
                                      "  - points: [[0.02, 0.02], [0.06, 0.03]]\n"
                                      "  - points: [[0.05, 0.04], [0.40, 0.04]]\n";
  const auto r = run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan",
                                              dir + "/far.yaml", "--log", dir + "/log.csv"});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_CONTAINS(
      ("sketchd: preflight failed: " + dir + "/far.yaml:6:5: stroke 1, point 1 (x 0.4000").c_str(),
      r.err.c_str());
  CHECK(!std::filesystem::exists(dir + "/log.csv"));
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, ABadPlanNamesItsLine) {
  const std::string dir = temp_dir("sketchd-bad");
  std::ofstream(dir + "/bad.yaml") << "version: 1\nunits: mm\nframe: table\nstrokes: []\n";
  const auto r = run_process(
      bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan", dir + "/bad.yaml"});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_CONTAINS((dir + "/bad.yaml:2:8: units: expected 'm'").c_str(), r.err.c_str());
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, SigtermDuringARealClockRunIsAControlledStop) {
  // Under qemu-i386 the static i686 sketchd aborts after the signal (joining the log thread
  // reports EDEADLK): an emulator artefact not seen natively or under qemu-aarch64, and not yet
  // checked on a 32-bit kernel (docs/cross.md). Skipped there, said so.
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  std::vector<std::string> args = {"--preserve-status", "-s", "TERM", "1.5"};
  for (const std::string& w : target_command(bin("sketchd"))) args.push_back(w);
  // The loop as a robot's (SCHED_FIFO 50 where the test is root).
  const std::string dir = temp_dir("sigterm");
  for (const std::string& a :
       std::vector<std::string>{"--config", realtime_setup(source("config/loopback.yaml"), dir),
                                "--plan", source("examples/plans/house.yaml"), "--clock", "real"})
    args.push_back(a);
  const auto r = run_process("/usr/bin/timeout", args);
  LONGS_EQUAL(3, r.exit_code);
  STRCMP_CONTAINS("sketchd: stopped by a signal after", r.out.c_str());
  STRCMP_CONTAINS("wake latency", r.out.c_str());
  STRCMP_CONTAINS("sketchd: stopped: stopped by a signal", r.err.c_str());
}

TEST(SketchdProcess, CyclesStopsEarlyWithAControlledStop) {
  const auto r =
      run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan",
                                   source("examples/plans/house.yaml"), "--cycles", "300"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("sketchd: cycle limit reached after", r.out.c_str());
}

namespace {
// The shipped loopback config with its backend block replaced by `backend_yaml`.
std::string mock_config(const std::string& dir, const std::string& backend_yaml) {
  std::string text = read_file(source("config/loopback.yaml"));
  const auto from = text.find("\nbackend:");
  const auto to = text.find("\ntool:");
  CHECK(from != std::string::npos && to != std::string::npos && to > from);
  text.replace(from, to - from, "\nbackend:\n" + backend_yaml);
  const std::string path = dir + "/mock.yaml";
  std::ofstream(path) << text;
  return path;
}
}  // namespace

TEST(SketchdProcess, DrawsOnAHardwarePacedBackendWithTheMeasuredTicks) {
  const std::string dir = temp_dir("sketchd-mock");
  const std::string cfg = mock_config(
      dir, "  type: mock\n  mock: {pacing: hardware, tick_s: 0.012, tick_jitter_s: 0.0005}\n");
  const auto r =
      run_process(bin("sketchd"), {"--config", cfg, "--plan", source("examples/plans/house.yaml"),
                                   "--stats", dir + "/s.json", "--log", dir + "/log.csv"});
  LONGS_EQUAL_TEXT(0, r.exit_code, r.err.c_str());
  STRCMP_CONTAINS("(hardware clock)", r.out.c_str());
  STRCMP_CONTAINS("tick interval", r.out.c_str());
  const std::string stats = read_file(dir + "/s.json");
  STRCMP_CONTAINS("\"clock\": \"hardware\"", stats.c_str());
  STRCMP_CONTAINS("\"tick_interval\": {", stats.c_str());
  STRCMP_CONTAINS("\"backend\": {\"name\": \"mock\", \"pacing\": \"hardware\"", stats.c_str());
  // The controller's time advanced by the measured ticks (12 ms ± 0.5), not the 10 ms period.
  std::istringstream log(read_file(dir + "/log.csv"));
  std::string line;
  std::getline(log, line);
  std::vector<double> t;
  while (std::getline(log, line)) t.push_back(std::stod(line));
  CHECK(t.size() > 1000);
  for (std::size_t i = 2; i < t.size(); ++i) {
    const double dt = t[i] - t[i - 1];
    CHECK_TEXT(dt > 0.0109 && dt < 0.0131, std::to_string(dt).c_str());
  }
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, AFailedWriteIsABackendFaultNamedByTheBackend) {
  const std::string dir = temp_dir("sketchd-mock-wf");
  const std::string cfg = mock_config(dir, "  type: mock\n  mock: {write_fault_at_cycle: 300}\n");
  const auto r = run_process(
      bin("sketchd"),
      {"--config", cfg, "--plan", source("examples/plans/house.yaml"), "--stats", dir + "/s.json"});
  LONGS_EQUAL(4, r.exit_code);
  STRCMP_CONTAINS("sketchd: backend fault after 302 cycles", r.out.c_str());
  STRCMP_CONTAINS("sketchd: backend: mock: write fault injected (write_fault_at_cycle)",
                  r.out.c_str());
  const std::string stats = read_file(dir + "/s.json");
  STRCMP_CONTAINS("\"reason\": \"backend fault\"", stats.c_str());
  STRCMP_CONTAINS("\"deactivated\": true", stats.c_str());
  STRCMP_CONTAINS("\"fault\": \"mock: write fault injected (write_fault_at_cycle)\"",
                  stats.c_str());
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, AFailedDeactivationHasItsOwnExitCodeOverADrawingThatFinished) {
  const std::string dir = temp_dir("sketchd-mock-deact");
  const std::string cfg = mock_config(dir, "  type: mock\n  mock: {fail_deactivate: true}\n");
  const auto r = run_process(
      bin("sketchd"),
      {"--config", cfg, "--plan", source("examples/plans/house.yaml"), "--stats", dir + "/s.json"});
  // The drawing itself finished ("done"), but the arm may still be energised: exit 11.
  LONGS_EQUAL(11, r.exit_code);
  STRCMP_CONTAINS("sketchd: done after", r.out.c_str());
  STRCMP_CONTAINS("sketchd: deactivate: mock: deactivate() fails (fail_deactivate is set)",
                  r.err.c_str());
  STRCMP_CONTAINS("the actuators may still be energised (exit 11)", r.err.c_str());
  const std::string stats = read_file(dir + "/s.json");
  STRCMP_CONTAINS("\"deactivated\": false", stats.c_str());
  STRCMP_CONTAINS("\"reason\": \"done\", \"exit_code\": 11", stats.c_str());
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, AFailedActivationExitsOneAndSaysWhy) {
  const std::string dir = temp_dir("sketchd-mock-act");
  const std::string cfg = mock_config(dir, "  type: mock\n  mock: {fail_activate: true}\n");
  const auto r = run_process(
      bin("sketchd"),
      {"--config", cfg, "--plan", source("examples/plans/house.yaml"), "--stats", dir + "/s.json"});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_EQUAL("sketchd: backend: mock: activate() fails (fail_activate is set)\n", r.err.c_str());
  CHECK(!std::filesystem::exists(dir + "/s.json"));
  std::filesystem::remove_all(dir);
}

TEST(SketchdProcess, ATouchOffWithTooLittleFreeAirIsRefusedBeforeAnythingMoves) {
  // The descent starts one lift above the configured paper; its contact test needs its first
  // 1.4 s (2.8 mm at 2 mm/s) and 0.5 mm more in free air. A 2 mm lift would read the paper as
  // free air.
  std::string text = read_file(source("config/loopback.yaml"));
  const auto pos = text.find("pen_up_lift_m: 0.01");
  CHECK(pos != std::string::npos);
  text.replace(pos, 19, "pen_up_lift_m: 0.002");
  const std::string dir = temp_dir("lift");
  std::ofstream(dir + "/robot.yaml") << text;
  const auto r = run_process(
      bin("sketchd"), {"--config", dir + "/robot.yaml", "--touch-off", "--log", dir + "/log.csv"});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_CONTAINS("table.pen_up_lift_m 2.0 mm is too low for the touch-off", r.err.c_str());
  STRCMP_CONTAINS("needs 3.3 mm of free air", r.err.c_str());
  CHECK(!std::filesystem::exists(dir + "/log.csv"));
  std::filesystem::remove_all(dir);
}
