// Pens, pen changes and refills as a plotter user runs them, on the loopback arm: a two-layer
// SVG gives two pens and one change; sketchd parks the arm at the change, waits for the
// operator (SIGUSR1) and goes on; a stop while it waits resumes with the new pen; a refill stop
// after its length of line.
#include <CppUTest/TestHarness.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/motion/plan.hpp"
#include "support/log_rows.hpp"
#include "support/process.hpp"
#include "support/stats.hpp"

using namespace sketchbot;
using namespace sketchbot::test;

namespace {

// Until `text` has appeared `times` times in the file (or 30 s). When it has not, the run is
// stopped (SIGTERM), so that the test does not wait for an operator who never comes.
bool wait_for_text(const std::string& file, const std::string& text, Background& run,
                   int times = 1);
// Until `text` has appeared `times` times in the file (or 30 s).
bool wait_for_text(const std::string& file, const std::string& text, int times = 1) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (std::chrono::steady_clock::now() < end) {
    const std::string s = read_file(file);
    int n = 0;
    for (std::size_t at = s.find(text); at != std::string::npos; at = s.find(text, at + 1)) ++n;
    if (n >= times) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return false;
}

bool wait_for_text(const std::string& file, const std::string& text, Background& run, int times) {
  if (wait_for_text(file, text, times)) return true;
  run.signal(SIGTERM);
  return false;
}

struct Files {
  std::string dir, config, plan;
};

// The two-pen house as sketch-plan plans it for the loopback arm (examples/plans/two-pens.yaml,
// from examples/drawings/two-pens.svg: the cross builds have no sketch-plan).
Files two_pen_plan(const std::string& tag) {
  Files f;
  f.dir = temp_dir(tag);
  f.config = source("config/loopback.yaml");
  f.plan = source("examples/plans/two-pens.yaml");
  return f;
}

std::vector<std::string> draw_args(const Files& f, const std::string& name) {
  return {"--config", f.config,
          "--plan",   f.plan,
          "--log",    f.dir + "/" + name + ".csv",
          "--stats",  f.dir + "/" + name + ".json"};
}

}  // namespace

TEST_GROUP(Pens){};

TEST(Pens, ATwoLayerSvgGivesTwoPensInTheLayersNumberedOrderAndOneChange) {
  Files f = two_pen_plan("pens-plan");
#ifdef SKETCHBOT_TEST_WITH_RENDER  // sketch-plan is built (vision): plan the SVG here
  f.plan = f.dir + "/pens.yaml";
  const ProcessResult p =
      run_process(bin("sketch-plan"), {source("examples/drawings/two-pens.svg"), "--config",
                                       f.config, "-o", f.plan, "--stats", f.dir + "/plan.json"});
  LONGS_EQUAL_TEXT(0, p.exit_code, (p.out + p.err).c_str());
  STRCMP_CONTAINS("\"pen_changes\": 1", read_file(f.dir + "/plan.json").c_str());
  {  // The bundled plan is what sketch-plan makes of the SVG (to 1 µm: the builds' rounding).
    config::Diagnostics da(f.plan), db("two-pens.yaml");
    const auto made = motion::load_plan(f.plan, da);
    const auto bundled = motion::load_plan(source("examples/plans/two-pens.yaml"), db);
    CHECK(made.has_value() && bundled.has_value());
    if (made && bundled) {
      LONGS_EQUAL(bundled->strokes.size(), made->strokes.size());
      for (std::size_t k = 0; k < made->strokes.size() && k < bundled->strokes.size(); ++k) {
        const auto &a = made->strokes[k], &b = bundled->strokes[k];
        LONGS_EQUAL(b.pen, a.pen);
        LONGS_EQUAL(b.points_m.size(), a.points_m.size());
        for (std::size_t i = 0; i < a.points_m.size() && i < b.points_m.size(); ++i) {
          DOUBLES_EQUAL(b.points_m[i][0], a.points_m[i][0], 1e-6);
          DOUBLES_EQUAL(b.points_m[i][1], a.points_m[i][1], 1e-6);
        }
      }
    }
  }
#endif
  config::Diagnostics d(f.plan);
  const auto plan = motion::load_plan(f.plan, d);
  CHECK_TEXT(plan.has_value(), d.format_all().c_str());
  LONGS_EQUAL(2, plan->pens.size());
  STRCMP_EQUAL("1 walls", plan->pens[0].name.c_str());  // "2 roof" comes first in the file
  STRCMP_EQUAL("2 roof", plan->pens[1].name.c_str());
  STRCMP_EQUAL("#d02020", plan->pens[1].colour.c_str());
  LONGS_EQUAL(1, plan->pen_changes());
  // The walls' three rectangles first, then the roof (its lines routed into one stroke; the
  // hidden guides not drawn).
  LONGS_EQUAL(4, plan->strokes.size());
  for (std::size_t k = 0; k < plan->strokes.size(); ++k)
    LONGS_EQUAL(k < 3 ? 0 : 1, plan->strokes[k].pen);
  // sketchd's check lists the stop.
  const ProcessResult c =
      run_process(bin("sketchd"), {"--config", f.config, "--plan", f.plan, "--check"});
  LONGS_EQUAL_TEXT(0, c.exit_code, c.err.c_str());
  STRCMP_CONTAINS(
      "1 stops for the operator (1 pen changes, 0 refills): after stroke 3, pen 2 "
      "(2 roof, #d02020)",
      c.out.c_str());
  std::filesystem::remove_all(f.dir);
}

TEST(Pens, SketchdWaitsParkedAtThePenChangeAndGoesOnAtSigusr1) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Files f = two_pen_plan("pens-change");
  const std::string err = f.dir + "/run.err";
  Background run(bin("sketchd"), draw_args(f, "run"), f.dir + "/run.out", err);
  CHECK(run.started());
  CHECK_TEXT(wait_for_text(err, "pen change after stroke 3 of 4", run), read_file(err).c_str());
  STRCMP_CONTAINS("put in pen 2 (2 roof, #d02020)", read_file(err).c_str());
  // It waits (a person's wait runs in real time on the virtual clock too).
  std::this_thread::sleep_for(std::chrono::milliseconds(1500));
  if (run.exited()) FAIL(read_file(err).c_str());
  run.signal(SIGUSR1);
  LONGS_EQUAL_TEXT(0, run.wait(), read_file(err).c_str());
  STRCMP_CONTAINS("going on at stroke 4", read_file(err).c_str());
  const rt::RunStats st = sketchd_stats(f.dir + "/run.json");
  CHECK(st.progress && st.progress->finished);
  if (st.progress) {
    LONGS_EQUAL(1, st.progress->changes);
    CHECK(st.progress->changed_s > 1.5);
    LONGS_EQUAL(0, st.progress->pauses);
  }
  // In the log: the pen up all through the change, parked at the lift or higher; the walls
  // before it, the roof after it.
  const std::vector<Row> rows = read_log(f.dir + "/run.csv");
  double paper = 1e9;
  for (const Row& r : rows)
    if (r.pen_down) paper = std::min(paper, r.ref[2]);
  int change = 0, parked = 0;
  bool after = false;
  const Row* prev = nullptr;
  for (const Row& r : rows) {
    if (r.phase == "change") {
      ++change;
      CHECK(!r.pen_down);
      CHECK(r.ref[2] >= paper - 1e-9);
      if (prev && prev->phase == "change" && prev->ref[2] == r.ref[2] && prev->ref[0] == r.ref[0]) {
        ++parked;
        CHECK(r.ref[2] >= paper + 0.010 - 1e-6);  // config/loopback.yaml's pen_up_lift_m
      }
      after = true;
    } else if (r.pen_down) {
      CHECK(after ? r.stroke >= 3 : r.stroke < 3);
    }
    prev = &r;
  }
  CHECK_TEXT(parked > 100, std::to_string(parked).c_str());
  CHECK(change > parked);
#ifdef SKETCHBOT_TEST_WITH_RENDER
  // sketch-render reports the wait apart from the stop.
  const ProcessResult rr = run_process(
      bin("sketch-render"), {"--plan", f.plan, "--log", f.dir + "/run.csv", "-o", f.dir});
  LONGS_EQUAL_TEXT(0, rr.exit_code, rr.err.c_str());
  STRCMP_CONTAINS("paused 0.00 s, pen changes", read_file(f.dir + "/report.txt").c_str());
#endif
  std::filesystem::remove_all(f.dir);
}

TEST(Pens, AStopWhileParkedForThePenChangeResumesWithTheNewPen) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  const Files f = two_pen_plan("pens-stop");
  const std::string err = f.dir + "/first.err";
  {
    Background run(bin("sketchd"), draw_args(f, "first"), f.dir + "/first.out", err);
    CHECK_TEXT(wait_for_text(err, "pen change after stroke 3", run), read_file(err).c_str());
    run.signal(SIGTERM);
    LONGS_EQUAL_TEXT(3, run.wait(), read_file(err).c_str());
  }
  const rt::RunStats first = sketchd_stats(f.dir + "/first.json");
  CHECK(first.progress.has_value());
  if (first.progress) {
    LONGS_EQUAL(3, first.progress->completed_strokes);
    CHECK(first.progress->stopped_at_change);
    CHECK(!first.progress->in_stroke.has_value());
  }
  std::vector<std::string> args = draw_args(f, "second");
  args.insert(args.end(), {"--resume", f.dir + "/first.json"});
  const ProcessResult r = run_process(bin("sketchd"), args);
  LONGS_EQUAL_TEXT(0, r.exit_code, r.err.c_str());
  STRCMP_CONTAINS("resuming at stroke 4 of 4", r.out.c_str());
  STRCMP_CONTAINS("this run starts with pen 2 (2 roof, #d02020)", r.out.c_str());
  for (const Row& row : read_log(f.dir + "/second.csv"))
    if (row.pen_down) CHECK(row.stroke >= 3);
  std::filesystem::remove_all(f.dir);
}

TEST(Pens, ARefillParksTheArmAfterItsLengthOfLine) {
  if (skip_under_emulator("qemu-i386", "signal delivery to the emulated process (docs/cross.md)"))
    return;
  Files f;
  f.dir = temp_dir("pens-refill");
  f.config = source("config/loopback.yaml");
  f.plan = source("examples/plans/house.yaml");
  // The house's pen-down line is 568 mm: with a refill every 250 mm, two stops.
  const ProcessResult c = run_process(bin("sketchd"), {"--config", f.config, "--plan", f.plan,
                                                       "--check", "--refill-every-m", "0.25"});
  LONGS_EQUAL_TEXT(0, c.exit_code, c.err.c_str());
  STRCMP_CONTAINS("2 stops for the operator (0 pen changes, 2 refills)", c.out.c_str());
  std::vector<std::string> args = draw_args(f, "refill");
  args.insert(args.end(), {"--refill-every-m", "0.25"});
  const std::string err = f.dir + "/refill.err";
  Background run(bin("sketchd"), args, f.dir + "/refill.out", err);
  for (int k = 1; k <= 2; ++k) {
    CHECK_TEXT(wait_for_text(err, "refill after stroke", run, k), read_file(err).c_str());
    std::this_thread::sleep_for(std::chrono::milliseconds(300));
    run.signal(SIGUSR1);
  }
  LONGS_EQUAL_TEXT(0, run.wait(), read_file(err).c_str());
  STRCMP_CONTAINS("refill the pen", read_file(err).c_str());
  const rt::RunStats st = sketchd_stats(f.dir + "/refill.json");
  CHECK(st.progress && st.progress->finished);
  if (st.progress) LONGS_EQUAL(2, st.progress->changes);
  std::filesystem::remove_all(f.dir);
}
