// sketchd --resume: the stats' progress read back, and the rest of a plan cut at the point the
// pen left it.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <fstream>

#include "sketchbot/rt/run_stats.hpp"
#include "sketchd/resume.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::tools;

namespace {

motion::Plan three_strokes() {
  motion::Plan p;
  p.source_file = "plan.yaml";
  motion::Stroke a, b, c;
  a.points_m = {{0.01, 0.01}, {0.05, 0.01}};
  b.points_m = {{0.01, 0.02}, {0.03, 0.02}, {0.03, 0.04}, {0.01, 0.04}, {0.01, 0.02}};
  b.closed = true;
  c.points_m = {{0.06, 0.02}, {0.08, 0.03}};
  p.strokes = {a, b, c};
  return p;
}

// The stats of a run of a 3-stroke plan that left stroke 2 at its point 2, as sketchd writes
// them; `edit` changes one piece of the text (bad input).
rt::RunStats stopped_run() {
  rt::RunStats s;
  s.reason = "stopped by a signal";
  s.exit_code = 3;
  rt::ProgressFigures& p = s.progress.emplace();
  p.plan_hash = "ab";
  p.config_hash = "cd";
  p.strokes = 3;
  p.completed_strokes = 1;
  p.in_stroke = rt::ProgressFigures::InStroke{1, 2, 0.02, 0.04};
  s.backend.name = "loopback";
  s.backend.pacing = "lockstep";
  return s;
}
std::string edited(const rt::RunStats& s, const std::string& from, const std::string& to) {
  std::string t = s.to_json();
  const auto at = t.find(from);
  CHECK_TEXT(at != std::string::npos, from.c_str());
  return t.replace(at, from.size(), to);
}

std::string write(const std::string& name, const std::string& text) {
  const std::string path = test::temp_dir("resume") + "/" + name;
  std::ofstream(path) << text;
  return path;
}

}  // namespace

// Where a drawing got to: `completed` strokes whole, or (with a point) left in the next.
ResumePoint at_point(int strokes, int completed, bool finished = false) {
  ResumePoint at;
  at.strokes = strokes;
  at.completed_strokes = completed;
  at.finished = finished;
  return at;
}
ResumePoint in_stroke(int strokes, int completed, int point, double x_m, double y_m) {
  ResumePoint at = at_point(strokes, completed);
  at.in_stroke = ResumePoint::InStroke{completed, point, x_m, y_m};
  return at;
}

TEST_GROUP(Resume){};

TEST(Resume, HashesAreFnv1aOfTheBytes) {
  // FNV-1a 64's published test values: "" and "a".
  STRCMP_EQUAL("cbf29ce484222325", text_hash("").c_str());
  STRCMP_EQUAL("af63dc4c8601ec8c", text_hash("a").c_str());
  const std::string f = write("h.txt", "a");
  STRCMP_EQUAL("af63dc4c8601ec8c", file_hash(f).c_str());
  STRCMP_EQUAL("", file_hash(f + ".missing").c_str());
}

TEST(Resume, MidStrokeTheRestStartsAtThePenOnItsPiece) {
  // On the piece from (0.03, 0.04) to (0.01, 0.04) at its point 2, 0.1 mm off it (the
  // reference rounding a corner is off the polyline).
  const ResumePoint at = in_stroke(3, 1, 2, 0.02, 0.0401);
  auto r = remaining_plan(three_strokes(), at);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().c_str());
  LONGS_EQUAL(1, r->first_stroke);
  LONGS_EQUAL(2, r->plan.strokes.size());
  const auto& s = r->plan.strokes.front().points_m;
  LONGS_EQUAL(3, s.size());  // the seam, then the stroke's points 3 and 4
  DOUBLES_EQUAL(0.02, s[0][0], 1e-12);
  DOUBLES_EQUAL(0.04, s[0][1], 1e-12);
  DOUBLES_EQUAL(0.01, s[1][0], 1e-12);
  DOUBLES_EQUAL(0.02, s[2][1], 1e-12);
  DOUBLES_EQUAL(1e-4, r->seam_offset_m, 1e-9);
  DOUBLES_EQUAL(0.02 + 0.02 + 0.01, r->drawn_m, 1e-12);
  LONGS_EQUAL(2, r->point_offset);
  CHECK(!r->plan.strokes.front().closed);
}

TEST(Resume, AroundACornerEitherNeighbouringPieceIsTried) {
  // An arc's piece is numbered by its corner: point 1 is (0.03, 0.02); the pen was just past it.
  const ResumePoint at = in_stroke(3, 1, 1, 0.0301, 0.0215);
  auto r = remaining_plan(three_strokes(), at);
  CHECK(r.ok());
  const auto& s = r->plan.strokes.front().points_m;
  DOUBLES_EQUAL(0.03, s[0][0], 1e-12);
  DOUBLES_EQUAL(0.0215, s[0][1], 1e-12);
  LONGS_EQUAL(4, s.size());
}

TEST(Resume, BetweenStrokesTheRestIsTheNextStrokesWhole) {
  const ResumePoint at = at_point(3, 2);
  auto r = remaining_plan(three_strokes(), at);
  CHECK(r.ok());
  LONGS_EQUAL(2, r->first_stroke);
  LONGS_EQUAL(1, r->plan.strokes.size());
  LONGS_EQUAL(2, r->plan.strokes.front().points_m.size());
}

TEST(Resume, AtAStrokesEndThatStrokeIsDone) {
  const ResumePoint at = in_stroke(3, 0, 0, 0.05, 0.01);
  auto r = remaining_plan(three_strokes(), at);
  CHECK(r.ok());
  LONGS_EQUAL(1, r->first_stroke);
  LONGS_EQUAL(2, r->plan.strokes.size());
}

TEST(Resume, WhatDoesNotFitThePlanIsRefused) {
  auto msg = [](const ResumePoint& at) {
    auto r = remaining_plan(three_strokes(), at);
    return r.ok() ? std::string("accepted") : r.error();
  };
  STRCMP_CONTAINS("a plan of 5 strokes; this one has 3", msg(at_point(5, 1)).c_str());
  STRCMP_CONTAINS("finished", msg(at_point(3, 3)).c_str());
  STRCMP_CONTAINS("finished", msg(at_point(3, 1, true)).c_str());
  STRCMP_CONTAINS("at its point 9, which it does not have",
                  msg(in_stroke(3, 1, 9, 0.02, 0.02)).c_str());
  STRCMP_CONTAINS("mm from it: not this plan's point", msg(in_stroke(3, 1, 0, 0.02, 0.03)).c_str());
}

TEST(Resume, TheStatsProgressIsReadWithItsPlaceOnError) {
  const std::string good = write("good.json", stopped_run().to_json());
  auto r = read_resume(good);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().c_str());
  STRCMP_EQUAL("ab", r->plan_hash.c_str());
  LONGS_EQUAL(3, r->strokes);
  LONGS_EQUAL(1, r->completed_strokes);
  CHECK(r->in_stroke.has_value());
  LONGS_EQUAL(2, r->in_stroke->point);
  DOUBLES_EQUAL(0.04, r->in_stroke->y_m, 0);

  auto error_of = [](const std::string& path) {
    auto e = read_resume(path);
    return e.ok() ? std::string("accepted") : e.error();
  };
  rt::RunStats touch = stopped_run();  // a touch-off's stats: no progress
  touch.progress.reset();
  touch.touch_off.emplace();
  STRCMP_CONTAINS("no \"progress\" block", error_of(write("none.json", touch.to_json())).c_str());
  const std::string bad = write(
      "bad.json", edited(stopped_run(), "\"completed_strokes\": 1", "\"completed_strokes\": -2"));
  const std::string e = error_of(bad);
  STRCMP_CONTAINS("bad.json:5:", e.c_str());  // the progress block's line
  STRCMP_CONTAINS("completed_strokes", e.c_str());
  rt::RunStats more = stopped_run();
  more.progress->completed_strokes = 4;
  more.progress->in_stroke.reset();
  STRCMP_CONTAINS("more than the plan's 3 strokes",
                  error_of(write("more.json", more.to_json())).c_str());
  STRCMP_CONTAINS("cannot", error_of(bad + ".missing").c_str());
}

TEST(Resume, TheStatsOfADryRunAreRefused) {
  // A dry run draws one lift above the paper: resuming from it would skip strokes never inked.
  rt::RunStats dry_run = stopped_run();
  dry_run.progress->dry_run = true;
  auto r = read_resume(write("dry.json", dry_run.to_json()));
  CHECK(!r.ok());
  STRCMP_CONTAINS("dry.json: the stats of a dry run (--dry-run)", r.error().c_str());
  STRCMP_CONTAINS("inked nothing", r.error().c_str());
  CHECK(read_resume(write("inked.json", stopped_run().to_json())).ok());
}

TEST(Resume, RepeatedPointsDoNotShiftTheTrimmedStrokesPointNumbers) {
  // The second stroke with its points 2 and 4 given twice: the trimmed stroke's point i is the
  // original's i + point_offset, as the timed path numbers its pieces by plan points.
  motion::Plan plan = three_strokes();
  plan.strokes[1].points_m = {{0.01, 0.02}, {0.03, 0.02}, {0.03, 0.04}, {0.03, 0.04},
                              {0.01, 0.04}, {0.01, 0.04}, {0.01, 0.02}};
  const ResumePoint at = in_stroke(3, 1, 1, 0.03, 0.03);  // halfway up the right side
  auto r = remaining_plan(plan, at);
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().c_str());
  LONGS_EQUAL(1, r->point_offset);
  const auto& s = r->plan.strokes.front().points_m;
  LONGS_EQUAL(plan.strokes[1].points_m.size() - 1, s.size());
  for (std::size_t i = 1; i < s.size(); ++i) {
    const auto& o = plan.strokes[1].points_m[i + static_cast<std::size_t>(r->point_offset)];
    DOUBLES_EQUAL(o[0], s[i][0], 0);
    DOUBLES_EQUAL(o[1], s[i][1], 0);
  }
  // A pen at the end of a stroke whose last points repeat: that stroke is done.
  const ResumePoint end = in_stroke(3, 1, 5, 0.01, 0.02);
  auto e = remaining_plan(plan, end);
  CHECK(e.ok());
  LONGS_EQUAL(2, e->first_stroke);
}

TEST(Resume, ARunStoppedBeforeItsFirstPenDownKeepsTheSeamItWasGiven) {
  const ResumePoint given = in_stroke(3, 1, 2, 0.02, 0.0401);
  // Stopped in the approach (or the lowering onto the seam): nothing of stroke 1 drawn.
  rt::Progress before;
  before.completed = 1;
  ResumePoint r = recorded_progress(before, 1, 2, &given);
  CHECK(r.in_stroke.has_value());
  LONGS_EQUAL(1, r.completed_strokes);
  LONGS_EQUAL(1, r.in_stroke->stroke);
  LONGS_EQUAL(2, r.in_stroke->point);
  DOUBLES_EQUAL(0.02, r.in_stroke->x_m, 0);
  DOUBLES_EQUAL(0.0401, r.in_stroke->y_m, 0);
  // Stopped inside it: the trimmed stroke's point numbers shifted back to the original's.
  rt::Progress inside = before;
  inside.in_stroke = true;
  inside.point = 1;
  inside.x_m = 0.01;
  inside.y_m = 0.03;
  r = recorded_progress(inside, 1, 2, &given);
  LONGS_EQUAL(3, r.in_stroke->point);
  DOUBLES_EQUAL(0.03, r.in_stroke->y_m, 0);
  // Past it: the later strokes' numbers are the plan's own.
  rt::Progress later;
  later.completed = 2;
  later.in_stroke = true;
  later.point = 0;
  r = recorded_progress(later, 1, 2, &given);
  LONGS_EQUAL(2, r.completed_strokes);
  LONGS_EQUAL(0, r.in_stroke->point);
  // A fresh run stopped before its first pen-down has no seam.
  r = recorded_progress(rt::Progress{}, 0, 0, nullptr);
  CHECK_FALSE(r.in_stroke.has_value());
  LONGS_EQUAL(0, r.completed_strokes);
}
