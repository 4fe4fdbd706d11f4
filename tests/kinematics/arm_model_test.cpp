// Building the arm model from plain parameters and from a robot config (motion/geometry).
#include <CppUTest/TestHarness.h>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/arm_model.hpp"
#include "sketchbot/kinematics/calibration.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/ik.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::kinematics;

namespace {
config::RobotConfig loopback() {
  config::Diagnostics d("loopback.yaml");
  auto s = hal::backends::load_setup(test::source("config/loopback.yaml"), d);
  if (!s) FAIL(d.format_all().c_str());
  return s->robot;
}
}  // namespace

TEST_GROUP(ArmModel){};

TEST(ArmModel, ExactReducedParameters) {
  const ArmModel m = ArmModel::nao_default();
  DOUBLES_EQUAL(0.106066, m.l1_m, 1e-6);
  DOUBLES_EQUAL(0.11370, m.l2_m, 1e-12);
  DOUBLES_EQUAL(-0.141897, m.delta_rad, 1e-6);
  DOUBLES_EQUAL(0.0, m.gamma_rad, 0);
  CHECK((m.shoulder_m - Vec3(0, -0.098, 0.100)).norm() == 0);
}

TEST(ArmModel, FromTheShippedConfig) {
  const auto m = motion::arm_model(loopback());
  if (!m) FAIL(m.error().c_str());
  DOUBLES_EQUAL(0.106066, m->l1_m, 1e-6);
  DOUBLES_EQUAL(-1.3265, m->limits[1].min_rad, 0);
}

TEST(ArmModel, PenOffOfTheArmPlaneIsRefused) {
  auto cfg = loopback();
  cfg.tool.pen_offset_m = {0, 0, -0.01231};  // NAOqi's RArm point, RWristYaw held at 0
  const auto m = motion::arm_model(cfg);
  CHECK_FALSE(m.ok());
  STRCMP_CONTAINS("the pen tip is -12.310000 mm off the arm's plane", m.error().c_str());
}

TEST(ArmModel, InPlanePenChangesL2AndGamma) {
  auto cfg = loopback();
  cfg.tool.pen_offset_m = {0.02, 0.03, 0};
  const auto m = motion::arm_model(cfg);
  CHECK_TRUE(m.ok());
  DOUBLES_EQUAL(std::hypot(0.1337, 0.03), m->l2_m, 1e-12);
  DOUBLES_EQUAL(std::atan2(0.03, 0.1337), m->gamma_rad, 1e-12);
}

// The shipped region and its pen-up height must be reachable everywhere, through the shipped
// calibration, with the shipped limits: the numbers in config/loopback.yaml are derived, and
// this is where they are checked.
TEST(ArmModel, ShippedDrawingRegionIsReachableEverywhereAndLifted) {
  const auto cfg = loopback();
  const auto m = motion::arm_model(cfg);
  CHECK_TRUE(m.ok());
  const CalibrationResult c = motion::calibration(cfg.calibration);
  CHECK(c.status == CalibrationStatus::ok);
  const AffineMap& cal = c.map;
  const auto& t = cfg.table;
  int checked = 0;
  for (int i = 0; i <= 60; ++i) {
    for (int j = 0; j <= 40; ++j) {
      for (double z : {t.drawing_height_m, t.drawing_height_m + t.pen_up_lift_m}) {
        const Vec3 p_table(t.x_min_m + (t.x_max_m - t.x_min_m) * i / 60.0,
                           t.y_min_m + (t.y_max_m - t.y_min_m) * j / 40.0, z);
        DrivenJoints q;
        const IkStatus s = ik(*m, cal.apply(p_table), DrivenJoints::Zero(), q);
        if (s != IkStatus::ok) {
          FAIL(("table point (" + std::to_string(p_table.x()) + ", " + std::to_string(p_table.y()) +
                ", " + std::to_string(z) + "): " + std::string(to_string(s)))
                   .c_str());
        }
        ++checked;
      }
    }
  }
  LONGS_EQUAL(61 * 41 * 2, checked);
}

TEST(ArmModel, CalibrationFromConfigFitsPointPairs) {
  auto cfg = loopback();
  const AffineMap given = AffineMap::from_rows(*cfg.calibration.table_to_robot);
  cfg.calibration.table_to_robot.reset();
  cfg.calibration.method = kinematics::CalibrationMethod::rigid;
  for (const Vec3& t : {Vec3(0, 0, 0), Vec3(0.12, 0, 0), Vec3(0, 0.08, 0), Vec3(0.12, 0.08, 0)}) {
    const Vec3 r = given.apply(t);
    cfg.calibration.point_pairs.push_back({{t.x(), t.y(), t.z()}, {r.x(), r.y(), r.z()}});
  }
  const CalibrationResult fitted = motion::calibration(cfg.calibration);
  CHECK(fitted.status == CalibrationStatus::ok);
  CHECK((fitted.map.a - given.a).norm() < 1e-12);
  CHECK((fitted.map.t - given.t).norm() < 1e-12);
  cfg.calibration.method = kinematics::CalibrationMethod::four_point;  // flat table: singular
  CHECK(motion::calibration(cfg.calibration).status == CalibrationStatus::singular);
}
