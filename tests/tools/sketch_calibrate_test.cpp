// sketch-calibrate, run as a process.
#include <CppUTest/TestHarness.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>

#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"

using namespace sketchbot::test;

namespace {

struct Fixture {
  std::string dir = temp_dir("calib");
  ~Fixture() { std::filesystem::remove_all(dir); }
};

Eigen::Matrix3d truth_rotation() {
  return (Eigen::AngleAxisd(-std::numbers::pi / 2, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(0.03, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}
const Eigen::Vector3d kTruthT(0.065, -0.04, -0.05);

// 30 flat-table pairs with 0.3 mm noise on the robot side.
std::string pairs_csv(double noise) {
  std::mt19937_64 rng(41);
  std::uniform_real_distribution<double> ux(0, 0.12), uy(0, 0.08);
  std::normal_distribution<double> nd(0, noise);
  std::string s = "table_x,table_y,table_z,robot_x,robot_y,robot_z\n";
  for (int i = 0; i < 30; ++i) {
    const Eigen::Vector3d t(ux(rng), uy(rng), 0);
    const Eigen::Vector3d r =
        truth_rotation() * t + kTruthT + Eigen::Vector3d(nd(rng), nd(rng), nd(rng));
    char b[256];
    std::snprintf(b, sizeof b, "%.9f,%.9f,%.9f,%.9f,%.9f,%.9f\n", t.x(), t.y(), t.z(), r.x(), r.y(),
                  r.z());
    s += b;
  }
  return s;
}

}  // namespace

TEST_GROUP(SketchCalibrate) {
  Fixture f;
};

TEST(SketchCalibrate, LsqFitWritesACalibrationBlockTheConfigLoaderAccepts) {
  const std::string csv = f.dir + "/pairs.csv", out = f.dir + "/cal.yaml";
  std::ofstream(csv) << pairs_csv(0.0003);
  const auto r = run_process(bin("sketch-calibrate"), {csv, "--method", "lsq", "-o", out});
  if (r.exit_code != 0) FAIL(r.err.c_str());
  STRCMP_CONTAINS("leave-one-out over 30 pairs, in cm^2", r.out.c_str());
  // Splice the block into the shipped config in place of its calibration and load it.
  std::string cfg = read_file(source("config/loopback.yaml"));
  const auto from = cfg.find("\ncalibration:") + 1, to = cfg.find("\nloop:");
  std::string block = read_file(out);
  cfg.replace(from, to - from, block);
  sketchbot::config::Diagnostics d("spliced.yaml");
  auto loaded = sketchbot::hal::backends::parse_setup(cfg, d);
  if (!loaded) FAIL(d.format_all().c_str());
  const auto& t = *loaded->robot.calibration.table_to_robot;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) DOUBLES_EQUAL(truth_rotation()(i, j), t[i][j], 0.02);
    DOUBLES_EQUAL(kTruthT[i], t[i][3], 0.001);
  }
}

TEST(SketchCalibrate, FourPointOnAFlatTableIsRefusedAndWritesNothing) {
  const std::string csv = f.dir + "/pairs.csv", out = f.dir + "/cal.yaml";
  std::ofstream(csv) << pairs_csv(0.0);
  const auto r = run_process(bin("sketch-calibrate"), {csv, "--method", "four-point", "-o", out});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_CONTAINS("four-point fit failed (singular): the four table points are coplanar",
                  r.err.c_str());
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST(SketchCalibrate, HoldoutReportsOnTheHeldOutPairs) {
  const std::string csv = f.dir + "/pairs.csv";
  std::ofstream(csv) << pairs_csv(0.0003);
  const auto r =
      run_process(bin("sketch-calibrate"), {csv, "--method", "rigid", "--holdout", "10"});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("rigid fit of 20 pairs", r.out.c_str());
  STRCMP_CONTAINS("held-out 10 pairs", r.out.c_str());
  STRCMP_CONTAINS("calibration:\n  table_to_robot:\n", r.out.c_str());
}

TEST(SketchCalibrate, BadRowsNameFileAndLineAndWriteNothing) {
  const std::string csv = f.dir + "/pairs.csv", out = f.dir + "/cal.yaml";
  std::string text = pairs_csv(0.0);
  text += "0.1,0.1,0,0.2\n0.1,zz,0,0.2,0.1,0\n";
  std::ofstream(csv) << text;
  const auto r = run_process(bin("sketch-calibrate"), {csv, "-o", out});
  LONGS_EQUAL(1, r.exit_code);
  STRCMP_EQUAL(
      (csv + ":32: expected 6 values, got 4\n" + csv + ":33: field 2 'zz' is not a number\n")
          .c_str(),
      r.err.c_str());
  CHECK_FALSE(std::filesystem::exists(out));
}

TEST(SketchCalibrate, UsageErrors) {
  auto r = run_process(bin("sketch-calibrate"), {});
  LONGS_EQUAL(2, r.exit_code);
  r = run_process(bin("sketch-calibrate"), {"x.csv", "--method", "magic"});
  LONGS_EQUAL(2, r.exit_code);
  STRCMP_CONTAINS("--method: 'magic' is not four-point, lsq or rigid", r.err.c_str());
  r = run_process(bin("sketch-calibrate"), {"/nonexistent.csv"});
  LONGS_EQUAL(1, r.exit_code);
}
