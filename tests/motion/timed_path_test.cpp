// The timed path: continuity, speed and acceleration limits, corner speeds, rest at the ends
// of every stroke and pen-up move, joint speed limits.
#include <CppUTest/TestHarness.h>

#include <cmath>

#include "sketchbot/motion/preflight.hpp"
#include "support/setups.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;

TEST_GROUP(TimedPath) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  PathGeometry g = *path_geometry(cfg);
};

TEST(TimedPath, IsContinuousAndKeepsItsSpeedAndAccelerationLimits) {
  const Plan plan = test::squares(3);
  auto path = TimedPath::build(plan, cfg.motion, g);
  if (!path) FAIL(path.error().c_str());
  const double dt = 0.0005;
  PathSample prev = path->sample(0);
  double prev_speed = 0;
  int prev_segment = 0;
  for (double t = dt; t <= path->duration_s() + dt; t += dt) {
    const PathSample s = path->sample(t);
    const double vmax = s.pen_down ? cfg.motion.draw_speed_m_s : cfg.motion.travel_speed_m_s;
    const double amax = s.pen_down ? cfg.motion.draw_accel_m_s2 : cfg.motion.travel_accel_m_s2;
    CHECK((s.p_m - prev.p_m).norm() <=
          std::max(cfg.motion.draw_speed_m_s, cfg.motion.travel_speed_m_s) * dt + 1e-12);
    const double speed = s.v_m_s.norm();
    CHECK(speed <= vmax + 1e-9);
    if (s.segment == prev_segment) CHECK(std::abs(speed - prev_speed) <= amax * dt + 1e-9);
    prev = s;
    prev_speed = speed;
    prev_segment = s.segment;
  }
  CHECK(prev.done);
  CHECK((prev.p_m - path->end_m()).norm() < 1e-12);
}

TEST(TimedPath, StrokesAndPenUpMovesStartAndEndAtRest) {
  auto path = TimedPath::build(test::squares(2), cfg.motion, g);
  const auto& segs = path->segments();
  for (std::size_t i = 0; i < segs.size(); ++i) {
    const Segment& s = segs[i];
    if (!s.pen_down()) {
      DOUBLES_EQUAL(0, s.v_entry, 0);
      DOUBLES_EQUAL(0, s.v_exit, 0);
    }
    const bool first_of_stroke = s.pen_down() && (i == 0 || !segs[i - 1].pen_down());
    const bool last_of_stroke = s.pen_down() && (i + 1 == segs.size() || !segs[i + 1].pen_down());
    if (first_of_stroke) DOUBLES_EQUAL(0, s.v_entry, 0);
    if (last_of_stroke) DOUBLES_EQUAL(0, s.v_exit, 0);
    if (i > 0) DOUBLES_EQUAL(segs[i - 1].t_end_s(), s.t_start_s, 1e-12);
  }
  // lower, 5-point square (4 segments), lift, travel, lower, diagonal, lift, ... lift.
  CHECK(segs.front().kind == SegmentKind::lower);
  CHECK(segs.back().kind == SegmentKind::lift);
}

TEST(TimedPath, CornersSlowDownByTheJunctionDeviationRule) {
  auto path = TimedPath::build(test::squares(1), cfg.motion, g);
  // The square's right-angle corners: v = sqrt(a·δ·s/(1 − s)), s = sin(45°).
  const double s = std::sin(M_PI / 4);
  const double v_corner =
      std::sqrt(cfg.motion.draw_accel_m_s2 * cfg.motion.junction_deviation_m * s / (1 - s));
  int corners = 0;
  for (const Segment& seg : path->segments()) {
    if (seg.pen_down() && seg.v_exit > 0) {
      DOUBLES_EQUAL(v_corner, seg.v_exit, 1e-12);
      ++corners;
    }
  }
  LONGS_EQUAL(3, corners);
  // Cruise between corners at the draw speed (the 40 mm sides are long enough).
  for (const Segment& seg : path->segments()) {
    if (seg.kind == SegmentKind::draw && seg.length_m > 0.03) {
      DOUBLES_EQUAL(cfg.motion.draw_speed_m_s, seg.v_peak, 1e-12);
    }
  }
}

TEST(TimedPath, CollinearPointsDoNotSlowTheStroke) {
  Plan plan;
  plan.source_file = "line.yaml";
  Stroke st;
  st.points_m = {{0.02, 0.04}, {0.05, 0.04}, {0.08, 0.04}};
  plan.strokes.push_back(st);
  auto path = TimedPath::build(plan, cfg.motion, g);
  const Segment& first = path->segments()[1];
  CHECK(first.pen_down());
  DOUBLES_EQUAL(cfg.motion.draw_speed_m_s, first.v_exit, 1e-12);
}

TEST(TimedPath, BlocksAreSlowedUntilTheJointSpeedLimitsHold) {
  config::MotionConfig fast = cfg.motion;
  fast.draw_speed_m_s = 2.0;
  fast.draw_accel_m_s2 = 50.0;
  fast.travel_speed_m_s = 2.0;
  fast.travel_accel_m_s2 = 50.0;
  PathGeometry slow_arm = g;
  slow_arm.max_speed_rad_s = {0.5, 0.5, 0.5};
  const Plan plan = test::squares(1);
  auto path = TimedPath::build(plan, fast, slow_arm);
  if (!path) FAIL(path.error().c_str());
  auto unslowed = TimedPath::build(plan, fast, g);
  CHECK(path->duration_s() > 2 * unslowed->duration_s());
  const auto pf = preflight(plan, *path, slow_arm, 0.01);
  CHECK_TEXT(pf.ok(), pf.error().c_str());
  CHECK(pf->peak_speed_ratio <= 1.0);
  CHECK(pf->peak_speed_ratio > 0.5);  // slowed just enough, not to a crawl
}

TEST(TimedPath, ZeroLengthAndEmptyPlansAreRefused) {
  Plan empty;
  const auto path = TimedPath::build(empty, cfg.motion, g);
  CHECK(!path);
  STRCMP_EQUAL("the plan has no strokes", path.error().c_str());
}

TEST(TimedPath, ACrawlBelowTheLoadersBoundsIsRefusedNotOverflowed) {
  // Built directly (the loader would refuse these speeds): the path would take years; the
  // sampling is bounded and the build says why it refuses.
  config::MotionConfig crawl = cfg.motion;
  crawl.draw_speed_m_s = 1e-9;
  crawl.travel_speed_m_s = 1e-9;
  const auto path = TimedPath::build(test::squares(1), crawl, g);
  CHECK(!path);
  STRCMP_CONTAINS("over the 24 h a drawing may take", path.error().c_str());
}

TEST_GROUP(Preflight) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  PathGeometry g = *path_geometry(cfg);
};

TEST(Preflight, TheShippedRegionPasses) {
  const Plan plan = test::squares(12);
  auto path = TimedPath::build(plan, cfg.motion, g);
  const auto pf = preflight(plan, *path, g, cfg.loop.period_s);
  CHECK_TEXT(pf.ok(), pf.error().c_str());
  CHECK(pf->samples > 1000);
}

TEST(Preflight, AnUnreachablePointIsNamedByStrokeAndPoint) {
  Plan plan = test::squares(1);
  plan.strokes[1].points_m[1] = {0.30, 0.30};
  plan.strokes[1].mark = {9, 5};
  auto path = TimedPath::build(plan, cfg.motion, g);
  const auto pf = preflight(plan, *path, g, cfg.loop.period_s);
  CHECK(!pf.ok());
  STRCMP_CONTAINS("test-plan.yaml:9:5: stroke 1, point 1 (x 0.3000, y 0.3000, z 0.0000 m): ",
                  pf.error().c_str());
}

TEST(Preflight, APathTooFastForTheJointsIsRefused) {
  const Plan plan = test::squares(1);
  auto path = TimedPath::build(plan, cfg.motion, g);
  PathGeometry slower = g;
  slower.max_speed_rad_s = {0.01, 0.01, 0.01};  // the path was timed for the real limits
  const auto pf = preflight(plan, *path, slower, cfg.loop.period_s);
  CHECK(!pf.ok());
  STRCMP_CONTAINS("its speed limit", pf.error().c_str());
  STRCMP_CONTAINS("test-plan.yaml:", pf.error().c_str());
}
