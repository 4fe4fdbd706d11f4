// The timed path: position and velocity continuous everywhere (every blend), the speed and
// acceleration limits, corners rounded within the tolerance, the clearance rule of the pen-up
// hops, rest where the pen meets the paper, joint speed limits only where they bind, and no
// allocation per sample.
#include <CppUTest/TestHarness.h>

#include <cmath>

#include "sketchbot/motion/preflight.hpp"
#include "support/alloc_counter.hpp"
#include "support/setups.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using Eigen::Vector3d;

namespace {

// Distance from p to the polyline of a stroke (in the plane z = z0).
double distance_to_stroke(const Stroke& st, const Vector3d& p, double z0) {
  double best = 1e9;
  for (std::size_t i = 0; i + 1 < st.points_m.size(); ++i) {
    const Vector3d a(st.points_m[i][0], st.points_m[i][1], z0);
    const Vector3d b(st.points_m[i + 1][0], st.points_m[i + 1][1], z0);
    const Vector3d ab = b - a;
    const double L2 = ab.squaredNorm();
    const double x = L2 > 0 ? std::clamp((p - a).dot(ab) / L2, 0.0, 1.0) : 0.0;
    best = std::min(best, (a + x * ab - p).norm());
  }
  return best;
}

double horizontal(const Vector3d& a, const Vector3d& b) {
  return std::hypot(a.x() - b.x(), a.y() - b.y());
}

// Strokes that need every kind of hop: long ones, one under the short-hop threshold, one of
// zero length (a stroke starting where the last one ended), a curve of many short segments
// and a reversal.
Plan mixed_plan() {
  Plan p = test::squares(3);
  Stroke near;  // 3 mm from the last diagonal's end: a short hop
  const auto e = p.strokes.back().points_m.back();
  near.points_m = {{e[0] + 0.003, e[1]}, {e[0] + 0.003, e[1] - 0.01}};
  Stroke joined;  // starts where `near` ends
  joined.points_m = {near.points_m.back(), {e[0] - 0.01, e[1] - 0.01}, {e[0] + 0.0, e[1] - 0.01}};
  Stroke circle;
  for (int k = 0; k <= 400; ++k) {
    const double a = 2 * M_PI * k / 400;
    circle.points_m.push_back({0.06 + 0.015 * std::cos(a), 0.05 + 0.015 * std::sin(a)});
  }
  p.strokes.push_back(near);
  p.strokes.push_back(joined);
  p.strokes.push_back(circle);
  return p;
}

}  // namespace

TEST_GROUP(TimedPath) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  PathGeometry g = *path_geometry(cfg);
};

TEST(TimedPath, PositionAndVelocityAreContinuousAndWithinTheLimits) {
  const Plan plan = mixed_plan();
  auto path = TimedPath::build(plan, cfg.motion, g);
  if (!path) FAIL(path.error().c_str());
  const auto& m = cfg.motion;
  const double vmax_all = std::max(m.draw_speed_m_s, m.travel_speed_m_s);
  // Tangential and centripetal each within the limit: the vector at most √2 of it.
  const double amax_all = std::sqrt(2.0) * std::max(m.draw_accel_m_s2, m.travel_accel_m_s2);
  const double dt = 0.0005;
  PathSample prev = path->sample(0);
  double worst_dv = 0;
  for (double t = dt; t <= path->duration_s() + dt; t += dt) {
    const PathSample s = path->sample(t);
    const double vmax = s.pen_down ? m.draw_speed_m_s : m.travel_speed_m_s;
    CHECK((s.p_m - prev.p_m).norm() <= vmax_all * dt + 1e-12);
    CHECK(s.v_m_s.norm() <= vmax + 1e-9);
    worst_dv = std::max(worst_dv, (s.v_m_s - prev.v_m_s).norm() / dt);
    prev = s;
  }
  CHECK_TEXT(worst_dv <= amax_all * 1.001, std::to_string(worst_dv).c_str());
  CHECK(prev.done);
  CHECK((prev.p_m - path->end_m()).norm() < 1e-12);
  // Piece to piece: the position joins, and the direction too unless the pen stops there.
  const auto& segs = path->segments();
  for (std::size_t k = 1; k < segs.size(); ++k) {
    CHECK((segs[k - 1].to_m - segs[k].from_m).norm() < 1e-9);
    DOUBLES_EQUAL(segs[k - 1].t_end_s(), segs[k].t_start_s, 1e-12);
    DOUBLES_EQUAL(segs[k - 1].v_exit, segs[k].v_entry, 1e-12);
    Vector3d p, t_out, t_in;
    segs[k - 1].at(segs[k - 1].length_m, p, t_out);
    segs[k].at(0, p, t_in);
    if (segs[k].v_entry > 0) CHECK_TEXT((t_out - t_in).norm() < 1e-5, std::to_string(k).c_str());
  }
}

TEST(TimedPath, ThePenRestsAndMovesVerticallyWhereItMeetsOrLeavesThePaper) {
  const Plan plan = mixed_plan();
  auto path = TimedPath::build(plan, cfg.motion, g);
  const auto& segs = path->segments();
  int touches = 0;
  for (std::size_t k = 1; k < segs.size(); ++k) {
    if (segs[k - 1].pen_down() == segs[k].pen_down()) continue;
    ++touches;
    DOUBLES_EQUAL(0, segs[k].v_entry, 0);
    // The pen-up piece at the paper is vertical.
    const Segment& up = segs[k].pen_down() ? segs[k - 1] : segs[k];
    CHECK(!up.arc);
    DOUBLES_EQUAL(1.0, std::abs(up.dir.z()), 1e-12);
    CHECK(up.length_m >= kTakeoffVerticalM / 2 - 1e-12);
  }
  LONGS_EQUAL(2 * static_cast<int>(plan.strokes.size()), touches);
  CHECK(segs.front().kind == SegmentKind::lower);
  CHECK(segs.back().kind == SegmentKind::lift);
}

TEST(TimedPath, PenUpHopsKeepTheLiftHeightOutsideTheTakeOffAndLandingZones) {
  const Plan plan = mixed_plan();
  auto path = TimedPath::build(plan, cfg.motion, g);
  const double z0 = g.drawing_height_m, lift = g.lift_m;
  const double low = std::min(lift, cfg.motion.short_hop_height_m);
  int full_checked = 0, short_checked = 0;
  double lowest_full = 1e9;
  for (double t = 0; t <= path->duration_s(); t += 0.001) {
    const PathSample s = path->sample(t);
    if (s.pen_down || s.done) continue;
    CHECK(s.p_m.z() >= z0 - 1e-12);  // never below the paper
    // The hop's ends: the strokes around this sample.
    const Segment& seg = path->segments()[static_cast<std::size_t>(s.segment)];
    const int before = seg.kind == SegmentKind::lift ? seg.stroke : seg.stroke - 1;
    if (before < 0 || before + 1 >= static_cast<int>(plan.strokes.size())) continue;
    const auto& ea = plan.strokes[static_cast<std::size_t>(before)].points_m.back();
    const auto& sb = plan.strokes[static_cast<std::size_t>(before + 1)].points_m.front();
    const Vector3d A(ea[0], ea[1], z0), B(sb[0], sb[1], z0);
    const double D = horizontal(A, B);
    const double from_ends = std::min(horizontal(s.p_m, A), horizontal(s.p_m, B));
    if (D >= std::max(cfg.motion.short_hop_m, 2 * kTakeoffZoneM + 0.001)) {
      if (from_ends > kTakeoffZoneM) {
        CHECK(s.p_m.z() >= z0 + lift - 1e-9);
        lowest_full = std::min(lowest_full, s.p_m.z() - z0);
        ++full_checked;
      }
    } else if (from_ends > 1e-9) {
      CHECK(s.p_m.z() >= z0 + low / 2 - 1e-9);  // a short hop stays low but never touches
      CHECK(s.p_m.z() <= z0 + low + 1e-9);
      ++short_checked;
    }
  }
  CHECK(full_checked > 100);
  CHECK(short_checked > 10);
  CHECK(lowest_full < lift + 0.005);  // and does not fly needlessly high either
}

TEST(TimedPath, PenDownStaysWithinTheCornerToleranceOfThePolyline) {
  const Plan plan = mixed_plan();
  auto path = TimedPath::build(plan, cfg.motion, g);
  const double tol = cfg.motion.corner_tolerance_m;
  double worst = 0;
  int arcs = 0;
  for (const Segment& s : path->segments()) arcs += s.pen_down() && s.arc;
  CHECK(arcs > 400);
  for (double t = 0; t <= path->duration_s(); t += 0.002) {
    const PathSample s = path->sample(t);
    if (!s.pen_down) continue;
    worst = std::max(worst, distance_to_stroke(plan.strokes[static_cast<std::size_t>(s.stroke)],
                                               s.p_m, g.drawing_height_m));
  }
  CHECK_TEXT(worst <= tol + 1e-9, std::to_string(worst).c_str());
  CHECK(worst > 0.8 * tol);  // the right angles use the tolerance
}

TEST(TimedPath, CornersAreRoundedAtTheirCentripetalSpeedNotStopped) {
  auto path = TimedPath::build(test::squares(1), cfg.motion, g);
  const auto& m = cfg.motion;
  const double r = m.corner_tolerance_m / (1 - std::cos(M_PI / 4));
  int corners = 0;
  for (const Segment& seg : path->segments()) {
    if (!seg.pen_down()) continue;
    if (seg.arc) {
      DOUBLES_EQUAL(r, seg.radius_m, 1e-12);
      DOUBLES_EQUAL(std::sqrt(m.draw_accel_m_s2 * r), seg.v_peak, 1e-12);
      CHECK(seg.v_entry > 0);
      ++corners;
    } else if (seg.length_m > 0.03) {
      DOUBLES_EQUAL(m.draw_speed_m_s, seg.v_peak, 1e-12);  // cruise between the corners
    }
  }
  LONGS_EQUAL(3, corners);  // the closing corner is where the pen lands and leaves
}

TEST(TimedPath, ACurveOfManyShortSegmentsRunsAtNearlyTheCruise) {
  Plan plan;
  plan.source_file = "circle.yaml";
  Stroke st;
  for (int k = 0; k <= 400; ++k) {  // 0.24 mm segments
    const double a = 2 * M_PI * k / 400;
    st.points_m.push_back({0.06 + 0.015 * std::cos(a), 0.05 + 0.015 * std::sin(a)});
  }
  plan.strokes.push_back(st);
  auto path = TimedPath::build(plan, cfg.motion, g);
  double down_s = 0;
  for (const Segment& s : path->segments())
    if (s.pen_down()) down_s += s.duration_s();
  const double mean = path->pen_down_length_m() / down_s;
  CHECK_TEXT(mean > 0.97 * cfg.motion.draw_speed_m_s, std::to_string(mean).c_str());
}

TEST(TimedPath, CollinearPointsDoNotSlowTheStroke) {
  Plan plan;
  plan.source_file = "line.yaml";
  Stroke st;
  st.points_m = {{0.02, 0.04}, {0.05, 0.04}, {0.08, 0.04}};
  plan.strokes.push_back(st);
  auto path = TimedPath::build(plan, cfg.motion, g);
  int draw = 0;
  for (const Segment& s : path->segments()) {
    if (!s.pen_down()) continue;
    ++draw;
    if (draw == 1) DOUBLES_EQUAL(cfg.motion.draw_speed_m_s, s.v_exit, 1e-12);
  }
  LONGS_EQUAL(2, draw);
}

TEST(TimedPath, JointSpeedLimitsSlowThePathOnlyWhereTheyBind) {
  const Plan plan = test::squares(1);
  auto free = TimedPath::build(plan, cfg.motion, g);
  const auto pf_free = preflight(plan, *free, g, 0.01);
  CHECK(pf_free.ok());
  // Limits that the free path's fastest joint motion exceeds by 30 %: they bind there.
  PathGeometry slower = g;
  for (double& w : slower.max_speed_rad_s) w *= pf_free->peak_speed_ratio / 1.3;
  auto path = TimedPath::build(plan, cfg.motion, slower);
  if (!path) FAIL(path.error().c_str());
  CHECK(path->duration_s() > free->duration_s() + 0.05);
  const auto pf = preflight(plan, *path, slower, 0.01);
  CHECK_TEXT(pf.ok(), pf.error().c_str());
  CHECK(pf->peak_speed_ratio <= 1.0);
  CHECK(pf->peak_speed_ratio > 0.85);  // slowed just enough, not to a crawl
  // Elsewhere the pen keeps the cruise: a block slowed as a whole would never reach it.
  int at_cruise = 0;
  for (double t = 0; t <= path->duration_s(); t += 0.01) {
    const PathSample s = path->sample(t);
    if (s.pen_down && s.v_m_s.norm() >= cfg.motion.draw_speed_m_s - 1e-9) ++at_cruise;
  }
  CHECK_TEXT(at_cruise > 100, std::to_string(at_cruise).c_str());
}

TEST(TimedPath, ATooFastConfigIsSlowedForTheJoints) {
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
  CHECK(pf->peak_speed_ratio > 0.5);
}

TEST(TimedPath, SamplingAllocatesNothing) {
  const Plan plan = mixed_plan();
  auto path = TimedPath::build(plan, cfg.motion, g);
  double sum = 0;
  std::size_t n = 0;
  {
    test::AllocationCounter count;
    for (int k = 0; k < 20000; ++k) sum += path->sample(path->duration_s() * k / 20000).p_m.z();
    sum += path->sample(0.5).p_m.z();  // a jump back
    n = count.count();
  }
  LONGS_EQUAL(0, n);
  CHECK(sum > 0);
}

TEST(TimedPath, ZeroLengthAndEmptyPlansAreRefused) {
  Plan empty;
  const auto path = TimedPath::build(empty, cfg.motion, g);
  CHECK(!path);
  STRCMP_EQUAL("the plan has no strokes", path.error().c_str());
  // Strokes whose points all coincide (a point given three times), all at the same place:
  // with a lift, dots the pen lands on and leaves; with no lift, nothing has length at all.
  Plan dots;
  for (int i = 0; i < 3; ++i) {
    Stroke s;
    s.points_m = {{0.05, 0.03}, {0.05, 0.03}, {0.05, 0.03}};
    dots.strokes.push_back(s);
  }
  const auto drawn = TimedPath::build(dots, cfg.motion, g);
  CHECK_TEXT(drawn.ok(), drawn.ok() ? "" : drawn.error().c_str());
  CHECK(drawn->duration_s() > 0);
  DOUBLES_EQUAL(0, drawn->pen_down_length_m(), 0);
  PathGeometry flat = g;
  flat.lift_m = 0;
  const auto zero = TimedPath::build(dots, cfg.motion, flat);
  CHECK(!zero);
  STRCMP_EQUAL("every stroke of the plan has zero length", zero.error().c_str());
}

TEST(TimedPath, ACrawlBelowTheLoadersBoundsIsRefusedNotOverflowed) {
  // Built directly (the loader would refuse these speeds): the path would take years; the
  // build is bounded and says why it refuses.
  config::MotionConfig crawl = cfg.motion;
  crawl.draw_speed_m_s = 1e-9;
  crawl.travel_speed_m_s = 1e-9;
  const auto path = TimedPath::build(test::squares(1), crawl, g);
  CHECK(!path);
  STRCMP_CONTAINS("more than 24 h", path.error().c_str());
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
  STRCMP_CONTAINS("would move at", pf.error().c_str());
  STRCMP_CONTAINS("test-plan.yaml:", pf.error().c_str());
}

TEST(TimedPath, JointAccelerationLimitsHoldAtEverySampleAndSlowOnlyWhereTheyBind) {
  const Plan plan = test::squares(3);
  PathGeometry limited = g;
  limited.max_accel_rad_s2 = {1.0, 1.0, 1.0};
  auto path = TimedPath::build(plan, cfg.motion, limited);
  if (!path) FAIL(path.error().c_str());
  const double T = 0.002;
  kinematics::DrivenJoints q0, q1, q2, seed = kinematics::DrivenJoints::Zero();
  double worst = 0, worst_t = 0;
  CHECK(table_ik(limited, path->sample(0).p_m, seed, q0) == kinematics::IkStatus::ok);
  CHECK(table_ik(limited, path->sample(T).p_m, q0, q1) == kinematics::IkStatus::ok);
  for (double t = 2 * T; t <= path->duration_s(); t += T) {
    CHECK(table_ik(limited, path->sample(t).p_m, q1, q2) == kinematics::IkStatus::ok);
    for (int j = 0; j < 3; ++j) {
      const double acc = std::abs(q2[j] - 2 * q1[j] + q0[j]) / (T * T);
      if (acc > worst) worst = acc, worst_t = t;
    }
    q0 = q1;
    q1 = q2;
  }
  // Slowed where the limit binds (the corners), not everywhere: the sides still reach the
  // cruise, and the path is slower than without the limit.
  int at_cruise = 0;
  for (double t = 0; t <= path->duration_s(); t += 0.01) {
    const PathSample s = path->sample(t);
    if (s.pen_down && s.v_m_s.norm() >= cfg.motion.draw_speed_m_s - 1e-9) ++at_cruise;
  }
  CHECK_TEXT(at_cruise > 200, std::to_string(at_cruise).c_str());
  CHECK(path->duration_s() > TimedPath::build(plan, cfg.motion, g)->duration_s() + 0.5);
  const auto pf = preflight(plan, *path, limited, 0.01);
  CHECK_TEXT(pf.ok(), pf.error().c_str());
  CHECK(pf->peak_accel_ratio > 0.8 && pf->peak_accel_ratio <= 1.0);
  const PathSample at = path->sample(worst_t);
  const Segment& seg = path->segments()[static_cast<std::size_t>(at.segment)];
  CHECK_TEXT(worst <= 1.0, (std::to_string(worst) + " at t " + std::to_string(worst_t) + " seg " +
                            std::to_string(at.segment) + " " + to_string(seg.kind) +
                            (seg.arc ? " arc" : " line") + " v " + std::to_string(at.v_m_s.norm()))
                               .c_str());
}

TEST(Preflight, APathTimedWithoutAJointAccelerationLimitIsRefused) {
  const Plan plan = test::squares(1);
  auto path = TimedPath::build(plan, cfg.motion, g);  // no acceleration limit
  PathGeometry limited = g;
  limited.max_accel_rad_s2 = {0.2, 0.2, 0.2};
  const auto pf = preflight(plan, *path, limited, 0.01);
  CHECK(!pf.ok());
  STRCMP_CONTAINS("would accelerate at", pf.error().c_str());
  STRCMP_CONTAINS("test-plan.yaml:", pf.error().c_str());
}
