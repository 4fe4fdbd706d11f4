// sketchd's stats as one typed value: written, read back the same, and bad input refused
// with the file, line and column.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <string>

#include "sketchbot/rt/run_stats.hpp"

using namespace sketchbot;
using namespace sketchbot::rt;

namespace {

// A drawing run on a hardware-paced backend that ran hot and stopped mid-stroke.
RunStats drawing() {
  LoopTiming t;
  t.pacing = hal::Pacing::hardware;
  t.cycles = 730;
  t.overruns = 2;
  t.missed_slots = 1;
  t.compute.add(2'853);
  t.compute.add(897'049);
  t.tick_interval.add(10'000'000);
  RunStats s;
  s.timing = TimingFigures::of(t);
  s.reason = "stopped by a signal";
  s.exit_code = 3;
  s.startup_gap_ms = 0.0231;
  s.tracking_rms_mm = 0.46142;
  s.tracking_max_mm = 0.89691;
  s.temperature = TemperatureFigures{"RShoulderPitch", 35.34, 2, 4.257};
  ProgressFigures& p = s.progress.emplace();
  p.plan_hash = "e4251b8d7bc060d1";
  p.config_hash = "3844628da5f36701";
  p.strokes = 5;
  p.completed_strokes = 2;
  p.in_stroke = ProgressFigures::InStroke{2, 7, 0.0123456, -0.0234567};
  p.paused_s = 1.5;
  p.pauses = 1;
  p.resumed_from_stroke = 1;
  s.log_dropped = 0;
  s.log_rows = 730;
  s.log_writer = "SCHED_OTHER on CPUs 0,1";
  s.deactivated = true;
  s.backend.name = "dcm";
  s.backend.pacing = "hardware";
  s.backend.counters = {{"cycles", 1035}, {"last_dcm_time_ms", -2147483648.0}};
  s.config = "/tmp/robot \"one\".yaml";
  s.plan = "plan.yaml";
  return s;
}

}  // namespace

TEST_GROUP(RunStats){};

TEST(RunStats, WhatIsWrittenReadsBackTheSameAndWritesTheSameBytes) {
  const RunStats s = drawing();
  const std::string text = s.to_json();
  auto back = RunStats::parse(text, "stats.json");
  CHECK_TEXT(back.ok(), back ? "" : back.error().c_str());
  STRCMP_EQUAL(text.c_str(), back->to_json().c_str());
  LONGS_EQUAL(730, back->timing.cycles);
  STRCMP_EQUAL("hardware", back->timing.clock.c_str());
  CHECK(back->timing.tick_interval.has_value());
  DOUBLES_EQUAL(897.049, back->timing.compute.max_us, 1e-9);
  STRCMP_EQUAL("stopped by a signal", back->reason.c_str());
  LONGS_EQUAL(3, back->exit_code);
  DOUBLES_EQUAL(0.4614, back->tracking_rms_mm, 0);  // as written: 4 decimals
  STRCMP_EQUAL("RShoulderPitch", back->temperature->hottest_joint.c_str());
  DOUBLES_EQUAL(4.26, *back->temperature->first_hot_s, 1e-12);
  CHECK_FALSE(back->touch_off.has_value());
  LONGS_EQUAL(2, back->progress->completed_strokes);
  LONGS_EQUAL(7, back->progress->in_stroke->point);
  DOUBLES_EQUAL(-0.0234567, back->progress->in_stroke->y_m, 0);
  STRCMP_EQUAL("/tmp/robot \"one\".yaml", back->config.c_str());
  DOUBLES_EQUAL(1035, *back->backend.counter("cycles"), 0);
  DOUBLES_EQUAL(-2.14748e9, *back->backend.counter("last_dcm_time_ms"), 0);  // %.6g
  CHECK_FALSE(back->backend.counter("absent").has_value());
  // The figures as the file has them (what the tests and sketch-render read).
  STRCMP_CONTAINS("\"completed_strokes\": 2, \"last_completed_stroke\": 1", text.c_str());
  STRCMP_CONTAINS("\"compute\": {\"count\": 2, ", text.c_str());
}

TEST(RunStats, ATouchOffHasItsPointsAndNoProgress) {
  RunStats s = drawing();
  s.progress.reset();
  s.temperature.reset();
  const LoopTiming idle;  // a touch-off on the virtual clock that timed nothing
  s.timing = TimingFigures::of(idle);
  TouchOffFigures& t = s.touch_off.emplace();
  t.configured_height_m = 0.02;
  t.points = {{0.1, 0.05, true, 0.0182345, -0.0004}, {0.12, 0.05, false, 0.008, 0}};
  s.tracking_rms_mm = std::nan("");  // nothing drawn: written as null
  s.tracking_max_mm = std::nan("");
  const std::string text = s.to_json();
  STRCMP_CONTAINS("\"tracking_rms_mm\": null", text.c_str());
  auto back = RunStats::parse(text, "touch.json");
  CHECK_TEXT(back.ok(), back ? "" : back.error().c_str());
  STRCMP_EQUAL(text.c_str(), back->to_json().c_str());
  CHECK(std::isnan(back->tracking_rms_mm));
  CHECK_FALSE(back->timing.tick_interval.has_value());
  LONGS_EQUAL(2, back->touch_off->points.size());
  CHECK_FALSE(back->touch_off->points[1].contact);
  DOUBLES_EQUAL(0.0182345, back->touch_off->points[0].z_m, 1e-6);  // 6 decimals
  CHECK_FALSE(back->touch_off->height_m.has_value());
  CHECK_FALSE(back->progress.has_value());
}

TEST(RunStats, BadInputNamesTheFileLineAndKey) {
  const std::string text = drawing().to_json();
  auto error_of = [](const std::string& t) {
    auto r = RunStats::parse(t, "s.json");
    return r ? std::string("accepted") : r.error();
  };
  auto edit = [&](const std::string& from, const std::string& to) {
    std::string t = text;
    const auto at = t.find(from);
    CHECK_TEXT(at != std::string::npos, from.c_str());
    return t.replace(at, from.size(), to);
  };
  // A negative count, on the file's line 5 (the reason's line).
  const std::string neg = error_of(edit("\"exit_code\": 3", "\"exit_code\": -3"));
  STRCMP_CONTAINS("s.json:5:", neg.c_str());
  STRCMP_CONTAINS("exit_code", neg.c_str());
  // A key of another version is refused, named.
  STRCMP_CONTAINS("surprise",
                  error_of(edit("\"log_rows\"", "\"surprise\": 1, \"log_rows\"")).c_str());
  // A missing block, a wrong type, a backend counter that is not a number.
  STRCMP_CONTAINS("compute", error_of(edit("\"compute\"", "\"computed\"")).c_str());
  STRCMP_CONTAINS("finished", error_of(edit("\"finished\": false", "\"finished\": 3")).c_str());
  STRCMP_CONTAINS("backend.cycles",
                  error_of(edit("\"cycles\": 1035", "\"cycles\": \"many\"")).c_str());
  STRCMP_CONTAINS("s.json:", error_of("{\"cycles\": ").c_str());  // cut short: malformed
  auto missing = RunStats::load("/nonexistent/stats.json");
  CHECK_FALSE(missing.ok());
  STRCMP_CONTAINS("/nonexistent/stats.json", missing.error().c_str());
}
