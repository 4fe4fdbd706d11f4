// The workflow at the robot, run as a user runs it, on the loopback arm: a drawing stopped by
// SIGTERM mid-stroke and resumed from its stats (every stroke drawn once, the seam within 1 mm),
// a pause and its continuation by SIGUSR1, and the dry run one lift above the paper.
#include <CppUTest/TestHarness.h>

#include <poll.h>
#include <pty.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "support/four_strokes.hpp"
#include "support/log_rows.hpp"
#include "support/process.hpp"
#include "support/stats.hpp"

using namespace sketchbot;
using namespace sketchbot::test;

namespace {

using Polyline = std::vector<std::array<double, 2>>;
const std::vector<Polyline> kStrokes = four_strokes();
const char* kPlan = kFourStrokesPlan;

// Waits (up to 30 s) until the log being written shows the pen down on `stroke`.
bool wait_for_pen_down(const std::string& log, int stroke) {
  const std::string needle = ",draw," + std::to_string(stroke) + ",1,";
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < end) {
    if (read_file(log + ".tmp").find(needle) != std::string::npos) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

// Arc length along a polyline of the point nearest to p.
double arc_length_of(const Polyline& s, double x, double y) {
  double best = 1e300, at = 0, run = 0;
  for (std::size_t j = 0; j + 1 < s.size(); ++j) {
    const double dx = s[j + 1][0] - s[j][0], dy = s[j + 1][1] - s[j][1];
    const double len = std::hypot(dx, dy);
    const double u = std::clamp(((x - s[j][0]) * dx + (y - s[j][1]) * dy) / (len * len), 0.0, 1.0);
    const double d = std::hypot(s[j][0] + u * dx - x, s[j][1] + u * dy - y);
    if (d < best) {
      best = d;
      at = run + u * len;
    }
    run += len;
  }
  return at;
}
double length_of(const Polyline& s) {
  double l = 0;
  for (std::size_t j = 0; j + 1 < s.size(); ++j)
    l += std::hypot(s[j + 1][0] - s[j][0], s[j + 1][1] - s[j][1]);
  return l;
}

// The stretch of each stroke a log's pen-down reference covers: [from, to] in arc length
// (from > to: not drawn), and the first and last measured pen-down points.
struct Cover {
  double from = 1e300, to = -1e300;
  std::array<double, 2> first_meas{}, last_meas{};
  int rows = 0;
};
std::vector<Cover> coverage(const std::vector<Row>& rows) {
  std::vector<Cover> c(kStrokes.size());
  for (const Row& r : rows) {
    if (!r.pen_down || r.phase != "draw") continue;
    CHECK(r.stroke >= 0 && r.stroke < static_cast<int>(kStrokes.size()));
    Cover& k = c[static_cast<std::size_t>(r.stroke)];
    const double s =
        arc_length_of(kStrokes[static_cast<std::size_t>(r.stroke)], r.ref[0], r.ref[1]);
    k.from = std::min(k.from, s);
    k.to = std::max(k.to, s);
    if (k.rows == 0) k.first_meas = {r.meas[0], r.meas[1]};
    k.last_meas = {r.meas[0], r.meas[1]};
    ++k.rows;
  }
  return c;
}

// A run's progress as its stats record it (sketchd's --stats, read as --resume reads them).
rt::ProgressFigures progress_of(const std::string& stats_path) {
  const rt::RunStats s = test::sketchd_stats(stats_path);
  CHECK_TEXT(s.progress.has_value(), read_file(stats_path).c_str());
  return s.progress.value_or(rt::ProgressFigures{});
}

struct Files {
  std::string dir, config, plan;
  std::string config_text;  ///< what the set-up file holds
};
Files prepare(const std::string& tag) {
  Files f;
  f.dir = temp_dir(tag);
  f.config = f.dir + "/robot.yaml";
  f.plan = f.dir + "/plan.yaml";
  // Its real-clock runs as a robot's (realtime_setup: SCHED_FIFO where the test is root).
  f.config_text = read_file(realtime_setup(source("config/loopback.yaml"), f.dir));
  std::ofstream(f.config) << f.config_text;
  std::ofstream(f.plan) << kPlan;
  return f;
}

std::vector<std::string> draw_args(const Files& f, const std::string& name) {
  return {"--config", f.config,
          "--plan",   f.plan,
          "--log",    f.dir + "/" + name + ".csv",
          "--stats",  f.dir + "/" + name + ".json"};
}

}  // namespace

TEST_GROUP(RobotWorkflow){};

TEST(RobotWorkflow, SigtermMidStrokeThenResumeDrawsEveryStrokeOnce) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Files f = prepare("resume");
  // The first run, on the real clock: SIGTERM half a second into the second stroke.
  {
    std::vector<std::string> args = draw_args(f, "first");
    args.insert(args.end(), {"--clock", "real"});
    Background run(bin("sketchd"), args);
    CHECK(run.started());
    CHECK(wait_for_pen_down(f.dir + "/first.csv", 1));
    std::this_thread::sleep_for(std::chrono::milliseconds(500));
    run.signal(SIGTERM);
    LONGS_EQUAL(3, run.wait());
  }
  const rt::ProgressFigures first = progress_of(f.dir + "/first.json");
  CHECK_FALSE(first.finished);
  LONGS_EQUAL(1, first.completed_strokes);
  CHECK(first.in_stroke.has_value());
  LONGS_EQUAL(1, first.in_stroke ? first.in_stroke->stroke : -1);

  // A resume stopped before its first pen-down sample (30 cycles: in the approach) keeps the
  // seam it was given, so that resuming again neither redraws stroke 1 up to it nor skips it.
  {
    std::vector<std::string> args = draw_args(f, "mid");
    args.insert(args.end(), {"--resume", f.dir + "/first.json", "--cycles", "30"});
    const ProcessResult r = run_process(bin("sketchd"), args);
    LONGS_EQUAL_TEXT(0, r.exit_code, r.err.c_str());
    for (const Row& row : read_log(f.dir + "/mid.csv")) CHECK(!row.pen_down);
    const rt::ProgressFigures mid = progress_of(f.dir + "/mid.json");
    CHECK(mid.in_stroke.has_value());
    if (first.in_stroke && mid.in_stroke) {  // the same seam, as written (7 decimals)
      LONGS_EQUAL(first.in_stroke->stroke, mid.in_stroke->stroke);
      LONGS_EQUAL(first.in_stroke->point, mid.in_stroke->point);
      DOUBLES_EQUAL(first.in_stroke->x_m, mid.in_stroke->x_m, 0);
      DOUBLES_EQUAL(first.in_stroke->y_m, mid.in_stroke->y_m, 0);
    }
    LONGS_EQUAL(1, mid.completed_strokes);
  }

  // The resumed run, of the resumed run (on the virtual clock: it need not be the same).
  std::vector<std::string> args = draw_args(f, "second");
  args.insert(args.end(), {"--resume", f.dir + "/mid.json"});
  const ProcessResult r = run_process(bin("sketchd"), args);
  LONGS_EQUAL_TEXT(0, r.exit_code, r.err.c_str());
  STRCMP_CONTAINS("sketchd: resuming at stroke 2 of 4", r.out.c_str());
  const rt::ProgressFigures second = progress_of(f.dir + "/second.json");
  CHECK(second.finished);
  LONGS_EQUAL(4, second.completed_strokes);

  // The union of the two logs: strokes 0 in the first, 2 and 3 in the second, each whole; the
  // first run drew stroke 1 up to the seam, the second from it.
  const auto a = coverage(read_log(f.dir + "/first.csv"));
  const auto b = coverage(read_log(f.dir + "/second.csv"));
  const double end_tol = 0.3e-3;
  for (std::size_t k = 0; k < kStrokes.size(); ++k) {
    const double len = length_of(kStrokes[k]);
    const Cover& only = k == 0 ? a[k] : b[k];
    const Cover& none = k == 0 ? b[k] : a[k];
    if (k == 1) continue;
    CHECK_TEXT(only.from <= end_tol && only.to >= len - end_tol, std::to_string(k).c_str());
    LONGS_EQUAL_TEXT(0, none.rows, ("stroke drawn twice: " + std::to_string(k)).c_str());
  }
  const double len1 = length_of(kStrokes[1]);
  CHECK(a[1].from <= end_tol && b[1].to >= len1 - end_tol);
  CHECK(a[1].to > 0.005 && a[1].to < len1 - 0.005);  // it was stopped inside the stroke
  const double overlap = a[1].to - b[1].from;        // > 0: drawn twice there; < 0: a gap
  const double seam_meas =
      std::hypot(a[1].last_meas[0] - b[1].first_meas[0], a[1].last_meas[1] - b[1].first_meas[1]);
  UT_PRINT(("resume seam: the reference overlaps by " + std::to_string(overlap * 1e3) +
            " mm; the measured pen lands " + std::to_string(seam_meas * 1e3) +
            " mm from where it left")
               .c_str());
  CHECK(std::abs(overlap) <= 1e-3);
  CHECK(seam_meas <= 1e-3);

#ifdef SKETCHBOT_TEST_WITH_RENDER
  // sketch-render draws both logs as one drawing.
  std::filesystem::create_directories(f.dir + "/render");
  const ProcessResult render =
      run_process(bin("sketch-render"),
                  {"--plan", f.plan, "--log", f.dir + "/first.csv", "--log", f.dir + "/second.csv",
                   "--stats", f.dir + "/second.json", "-o", f.dir + "/render"});
  LONGS_EQUAL_TEXT(0, render.exit_code, render.err.c_str());
  STRCMP_CONTAINS("4 of 4 strokes drawn", render.out.c_str());
  CHECK(std::filesystem::file_size(f.dir + "/render/overlay.png") > 1000);
#endif

  // A resume of another plan, of another set-up, or of a finished drawing is refused.
  std::ofstream(f.plan, std::ios::app) << "# edited\n";
  ProcessResult e = run_process(bin("sketchd"), args);
  LONGS_EQUAL(1, e.exit_code);
  STRCMP_CONTAINS("was written for another plan", e.err.c_str());
  std::ofstream(f.plan) << kPlan;
  std::ofstream(f.config, std::ios::app) << "# edited\n";
  e = run_process(bin("sketchd"), args);
  LONGS_EQUAL(1, e.exit_code);
  STRCMP_CONTAINS("was written with another set-up", e.err.c_str());
  std::ofstream(f.config) << f.config_text;
  args.back() = f.dir + "/second.json";
  e = run_process(bin("sketchd"), args);
  LONGS_EQUAL(1, e.exit_code);
  STRCMP_CONTAINS("the drawing was finished: nothing is left", e.err.c_str());
  std::filesystem::remove_all(f.dir);
}

TEST(RobotWorkflow, Sigusr1PausesLiftingThePenAndASecondOneGoesOn) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Files f = prepare("pause");
  std::vector<std::string> args = draw_args(f, "run");
  args.insert(args.end(), {"--clock", "real"});
  Background run(bin("sketchd"), args);
  CHECK(run.started());
  CHECK(wait_for_pen_down(f.dir + "/run.csv", 2));
  std::this_thread::sleep_for(std::chrono::milliseconds(400));
  run.signal(SIGUSR1);
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  run.signal(SIGUSR1);
  LONGS_EQUAL(0, run.wait());
  const rt::ProgressFigures stats = progress_of(f.dir + "/run.json");
  LONGS_EQUAL(1, stats.pauses);
  const double paused = stats.paused_s;
  UT_PRINT(("pause: " + std::to_string(paused) + " s paused").c_str());
  CHECK_TEXT(paused > 1.4 && paused < 2.5,
             read_file(f.dir + "/run.json").c_str());  // 1.5 s wanted, then 0.5 s down
  CHECK(stats.finished);
  // In the log: the pen up one lift during the pause, and every stroke drawn once, whole.
  const auto rows = read_log(f.dir + "/run.csv");
  double z_paper = 1e300, z_pause = -1e300;
  int pause_rows = 0;
  for (const Row& r : rows) {
    if (r.pen_down) z_paper = std::min(z_paper, r.ref[2]);
    if (r.phase == "pause") {
      ++pause_rows;
      z_pause = std::max(z_pause, r.ref[2]);
      CHECK(!r.pen_down);
    }
  }
  CHECK(pause_rows > 150);
  DOUBLES_EQUAL(0.01, z_pause - z_paper, 1e-6);  // config/loopback.yaml's pen_up_lift_m
  const auto c = coverage(rows);
  for (std::size_t k = 0; k < kStrokes.size(); ++k) {
    CHECK(c[k].from <= 0.3e-3 && c[k].to >= length_of(kStrokes[k]) - 0.3e-3);
  }
  // No gap in stroke 2's reference across the pause: consecutive pen-down points are at most
  // one cycle's travel apart.
  double worst = 0;
  const Row* prev = nullptr;
  for (const Row& r : rows) {
    if (!r.pen_down || r.stroke != 2) continue;
    if (prev != nullptr)
      worst = std::max(worst, std::hypot(r.ref[0] - prev->ref[0], r.ref[1] - prev->ref[1]));
    prev = &r;
  }
  CHECK_TEXT(worst <= 0.25e-3, std::to_string(worst).c_str());
  std::filesystem::remove_all(f.dir);
}

TEST(RobotWorkflow, ADryRunDrawsThePlanOneLiftAboveThePaper) {
  const Files f = prepare("dry");
  std::vector<std::string> args = draw_args(f, "dry");
  args.push_back("--dry-run");
  const ProcessResult r = run_process(bin("sketchd"), args);
  LONGS_EQUAL_TEXT(0, r.exit_code, r.err.c_str());
  STRCMP_CONTAINS("dry run: every stroke 10.0 mm above the paper", r.out.c_str());
  const ProcessResult wet = run_process(bin("sketchd"), draw_args(f, "wet"));
  LONGS_EQUAL(0, wet.exit_code);
  // Over the table (the draw phase) the measured pen tip stays at least 9 mm above the paper
  // (table z 0 in config/loopback.yaml), where the real drawing touches it.
  double dry_low = 1e300, wet_low = 1e300;
  int dry_down = 0, wet_down = 0;
  for (const Row& row : read_log(f.dir + "/dry.csv")) {
    if (row.phase == "draw") dry_low = std::min(dry_low, row.meas[2]);
    dry_down += row.pen_down ? 1 : 0;
  }
  for (const Row& row : read_log(f.dir + "/wet.csv")) {
    if (row.phase == "draw") wet_low = std::min(wet_low, row.meas[2]);
    wet_down += row.pen_down ? 1 : 0;
  }
  UT_PRINT(("dry run: lowest pen tip over the table " + std::to_string(dry_low * 1e3) +
            " mm (the drawing: " + std::to_string(wet_low * 1e3) + " mm)")
               .c_str());
  CHECK(dry_low >= 0.009);
  CHECK(wet_low < 0.001);
  CHECK(std::abs(dry_down - wet_down) <= 5);  // the same plan, at the same pace
  const rt::RunStats dry = test::sketchd_stats(f.dir + "/dry.json");
  CHECK(dry.progress && dry.progress->dry_run);
  std::filesystem::remove_all(f.dir);
}

TEST(RobotWorkflow, ATouchOffThatFindsNoPaperStopsSafelyAndSaysSo) {
  // The loopback arm has no table under it: the pen goes down its whole travel (10 mm below the
  // configured paper), comes back up, and the run ends at rest with its own exit code.
  const Files f = prepare("touch");
  const ProcessResult r = run_process(
      bin("sketchd"), {"--config", f.config, "--touch-off", "--at", "0.05,0.04", "--log",
                       f.dir + "/t.csv", "--stats", f.dir + "/t.json", "--write"});
  LONGS_EQUAL_TEXT(12, r.exit_code, (r.out + r.err).c_str());
  STRCMP_CONTAINS("touch-off: point 1 (x 0.0500, y 0.0400 m): no contact down to 10.0 mm below",
                  r.out.c_str());
  STRCMP_CONTAINS("simulator: 0 of 5 actuators still in motor mode", r.out.c_str());
  STRCMP_CONTAINS("sketchd: stopped: no contact", r.err.c_str());
  STRCMP_CONTAINS(("--write: " + f.config + " not changed").c_str(), r.err.c_str());
  // The config is as it was; the log shows the descent, the way back up, then the stop.
  STRCMP_EQUAL(f.config_text.c_str(), read_file(f.config).c_str());
  const auto rows = read_log(f.dir + "/t.csv");
  double low = 1e300;
  bool up_again = false;
  for (const Row& row : rows) {
    if (row.phase == "probe") low = std::min(low, row.ref[2]);
    if (row.phase == "probe" && low < -0.009 && row.ref[2] > 0.0099) up_again = true;
  }
  DOUBLES_EQUAL(-0.010, low, 0.0005);
  CHECK(up_again);
  CHECK(rows.back().phase == "finished");
  const rt::RunStats touch = test::sketchd_stats(f.dir + "/t.json");
  CHECK(touch.touch_off && touch.touch_off->points.size() == 1 &&
        !touch.touch_off->points[0].contact);
  // Bad points are refused before anything moves.
  const ProcessResult far =
      run_process(bin("sketchd"), {"--config", f.config, "--touch-off", "--at", "0.5,0.04"});
  LONGS_EQUAL(1, far.exit_code);
  CHECK(!far.err.empty());
  const ProcessResult bad =
      run_process(bin("sketchd"), {"--config", f.config, "--touch-off", "--at", "5cm"});
  LONGS_EQUAL(2, bad.exit_code);
  STRCMP_CONTAINS("--at: '5cm' is not X,Y in metres", bad.err.c_str());
  std::filesystem::remove_all(f.dir);
}

TEST(RobotWorkflow, APressOfPOnTheTerminalPausesAndASecondGoesOn) {
  // sketchd on a pseudo-terminal, as a person runs it: the progress line is drawn there, and a
  // key read from it toggles the pause.
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Files f = prepare("keys");
  std::vector<std::string> words = target_command(bin("sketchd"));
  for (const std::string& a : draw_args(f, "run")) words.push_back(a);
  words.insert(words.end(), {"--clock", "real"});
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  int master = -1;
  const pid_t pid = forkpty(&master, nullptr, nullptr, nullptr);
  if (pid == 0) {
    execv(argv[0], argv.data());
    _exit(127);
  }
  CHECK(pid > 0);
  // Read the terminal until `want` shows, or the time is up.
  std::string screen;
  auto read_until = [&](const std::string& want, int seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(seconds);
    while (screen.find(want) == std::string::npos && std::chrono::steady_clock::now() < end) {
      pollfd p{master, POLLIN, 0};
      if (poll(&p, 1, 50) <= 0) continue;
      char buf[512];
      const ssize_t n = ::read(master, buf, sizeof buf);
      if (n <= 0) break;
      screen.append(buf, static_cast<std::size_t>(n));
    }
    return screen.find(want) != std::string::npos;
  };
  CHECK_TEXT(read_until("draw      stroke 2/4", 30), screen.c_str());
  CHECK(::write(master, "p", 1) == 1);
  CHECK_TEXT(read_until("pause     stroke 2/4", 10), screen.c_str());
  std::this_thread::sleep_for(std::chrono::milliseconds(1000));
  CHECK(::write(master, "p", 1) == 1);
  read_until("sketchd: done after", 40);
  int st = 0;
  waitpid(pid, &st, 0);
  ::close(master);
  CHECK(WIFEXITED(st));
  LONGS_EQUAL_TEXT(0, WEXITSTATUS(st), screen.c_str());
  const rt::ProgressFigures stats = progress_of(f.dir + "/run.json");
  LONGS_EQUAL(1, stats.pauses);
  CHECK(stats.paused_s > 0.9);
  CHECK(stats.finished);
  std::filesystem::remove_all(f.dir);
}
