// sketch-calibrate teach, run as a process against the loopback arm whose simulated joints a
// hand-guide script moves: the person putting the pen tip on each point, with their placement
// noise and the encoders' own. The fitted calibration must recover the placement the script
// was made from (not the set-up's) to within that noise.
#include <CppUTest/TestHarness.h>

#include <unistd.h>

#include <Eigen/Geometry>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/ik.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::test;

namespace {

struct Truth {
  Eigen::Matrix3d a;
  Eigen::Vector3d t;
  Eigen::Vector3d robot(double x, double y, double z) const {
    return a * Eigen::Vector3d(x, y, z) + t;
  }
};

// The set-up's placement turned 3° about the vertical and moved (4, -3, 2) mm.
Truth truth_of(const config::RobotConfig& cfg) {
  const auto& m = *cfg.calibration.table_to_robot;
  Eigen::Matrix3d a0;
  Eigen::Vector3d t0;
  for (int r = 0; r < 3; ++r) {
    for (int c = 0; c < 3; ++c)
      a0(r, c) = m[static_cast<std::size_t>(r)][static_cast<std::size_t>(c)];
    t0[r] = m[static_cast<std::size_t>(r)][3];
  }
  const Eigen::Matrix3d rz =
      Eigen::AngleAxisd(3.0 * std::numbers::pi / 180, Eigen::Vector3d::UnitZ()).toRotationMatrix();
  return {rz * a0, t0 + Eigen::Vector3d(0.004, -0.003, 0.002)};
}

// The tool's default points: the region's corners 10 mm in, and its centre.
std::vector<std::array<double, 2>> default_points(const config::TableConfig& t) {
  return {{t.x_min_m + 0.01, t.y_min_m + 0.01},
          {t.x_max_m - 0.01, t.y_min_m + 0.01},
          {t.x_max_m - 0.01, t.y_max_m - 0.01},
          {t.x_min_m + 0.01, t.y_max_m - 0.01},
          {(t.x_min_m + t.x_max_m) / 2, (t.y_min_m + t.y_max_m) / 2}};
}

// A script: hold the start 1 s, then per point a 2 s move and a 2.5 s hold, the pen placed
// with `placement_m` of noise; `displaced` (if >= 0) is put 5 mm off its point.
std::string script(const hal::backends::Setup& s, const Truth& truth, double placement_m,
                   int displaced = -1, double hold_start_s = 1.0) {
  const config::RobotConfig& cfg = s.robot;
  const kinematics::ArmModel arm = *motion::arm_model(cfg);
  const kinematics::JointLayout layout = cfg.layout();
  const auto start = hal::backends::start_angles(s);
  std::vector<double> q0;
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) q0.push_back(start[i].value_or(0.0));
  if (!cfg.safety.rest_pose_rad.empty()) q0 = cfg.safety.rest_pose_rad;  // where a NAO starts
  std::string out = "t_s";
  for (const auto& j : cfg.joints) out += "," + j.name;
  out += "\n";
  auto row = [&](double t, const std::vector<double>& q) {
    out += std::to_string(t);
    for (double v : q) out += "," + std::to_string(v);
    out += "\n";
  };
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, placement_m);
  row(0.0, q0);
  double t = hold_start_s;
  row(t, q0);
  kinematics::DrivenJoints seed;
  for (int k = 0; k < 3; ++k)
    seed[k] = q0[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
  const auto points = default_points(cfg.table);
  for (std::size_t k = 0; k < points.size(); ++k) {
    Eigen::Vector3d p = truth.robot(points[k][0], points[k][1], cfg.table.drawing_height_m);
    p += Eigen::Vector3d(noise(rng), noise(rng), 0.0);
    if (static_cast<int>(k) == displaced) p += Eigen::Vector3d(0.005, 0.0, 0.0);
    kinematics::DrivenJoints d;
    CHECK(kinematics::ik(arm, p, seed, d) == kinematics::IkStatus::ok);
    seed = d;
    std::vector<double> q = q0;
    for (int j = 0; j < 3; ++j)
      q[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(j)])] = d[j];
    row(t + 2.0, q);
    row(t + 4.5, q);
    t += 4.5;
  }
  return out;
}

struct Rig {
  std::string dir = temp_dir("teach");
  std::string config = dir + "/robot.yaml";
  hal::backends::Setup setup;
  Rig() {
    config::Diagnostics d("loopback.yaml");
    setup = *hal::backends::load_setup(source("config/loopback.yaml"), d);
  }
  ~Rig() { std::filesystem::remove_all(dir); }
  // The loopback set-up with the hand-guide script in its backend block.
  void write(const std::string& script_text, double noise_rad = 0.0002) {
    std::ofstream(dir + "/guide.csv") << script_text;
    std::string cfg = read_file(source("config/loopback.yaml"));
    const std::size_t at = cfg.find("backend:\n");
    cfg.insert(at + 9,
               "  hand_guide: {file: guide.csv, noise_rad: " + std::to_string(noise_rad) + "}\n");
    std::ofstream(config) << cfg;
  }
  ProcessResult teach(std::vector<std::string> extra = {}) {
    std::vector<std::string> args = {"teach", "--config", config, "--auto", "--clock", "virtual"};
    args.insert(args.end(), extra.begin(), extra.end());
    return run_process(bin("sketch-calibrate"), args);
  }
};

}  // namespace

TEST_GROUP(SketchCalibrateTeach){};

TEST(SketchCalibrateTeach, TheTaughtCalibrationRecoversThePlacementWithinTheNoise) {
  Rig rig;
  const Truth truth = truth_of(rig.setup.robot);
  const double placement = 0.0002;  // the person's hand: 0.2 mm
  rig.write(script(rig.setup, truth, placement));
  const ProcessResult r = rig.teach({"--write", "--pairs", rig.dir + "/pairs.csv"});
  LONGS_EQUAL_TEXT(0, r.exit_code, (r.out + r.err).c_str());
  STRCMP_CONTAINS("the joints limp (kp 0)", r.out.c_str());
  STRCMP_CONTAINS("point 5/5: recorded the pen tip", r.out.c_str());
  STRCMP_CONTAINS("calibration written", r.out.c_str());
  // The written set-up reads back, and maps every table point where the truth does.
  config::Diagnostics d(rig.config);
  auto taught = hal::backends::load_setup(rig.config, d);
  CHECK_TEXT(taught.has_value(), d.format_all().c_str());
  const auto& m = *taught->robot.calibration.table_to_robot;
  double worst = 0;
  for (double x = 0.0; x <= 0.12; x += 0.02) {
    for (double y = 0.0; y <= 0.08; y += 0.02) {
      Eigen::Vector3d p(0, 0, 0);
      for (int rr = 0; rr < 3; ++rr) {
        const auto& row = m[static_cast<std::size_t>(rr)];
        p[rr] = row[0] * x + row[1] * y + row[3];  // z = 0: the paper
      }
      worst = std::max(worst, (p - truth.robot(x, y, 0.0)).norm());
    }
  }
  UT_PRINT(("teach-in on the loopback arm: the taught map is at most " +
            std::to_string(worst * 1e3) + " mm from the truth over the region (placement noise " +
            std::to_string(placement * 1e3) + " mm)")
               .c_str());
  CHECK(worst < 4 * placement);
  // And it is not the set-up's old placement (3° and 5 mm off it).
  CHECK(std::abs(m[0][3] - (*rig.setup.robot.calibration.table_to_robot)[0][3]) > 0.003);
  // The pairs file is what sketch-calibrate PAIRS.csv reads.
  const ProcessResult again = run_process(bin("sketch-calibrate"), {rig.dir + "/pairs.csv"});
  LONGS_EQUAL(0, again.exit_code);
  // Only the calibration block changed: the rest of the file is the shipped set-up's.
  const std::string before = read_file(source("config/loopback.yaml"));
  const std::string after = read_file(rig.config);
  STRCMP_EQUAL(before.substr(0, before.find("calibration:")).c_str(),
               after.substr(0, after.find("calibration:")).c_str());
}

TEST(SketchCalibrateTeach, APointThatDisagreesIsFlaggedAndNothingIsWritten) {
  Rig rig;
  rig.write(script(rig.setup, truth_of(rig.setup.robot), 0.0001, 2));
  const std::string before = read_file(rig.config);
  const ProcessResult r = rig.teach({"--write"});
  LONGS_EQUAL_TEXT(1, r.exit_code, r.out.c_str());
  STRCMP_CONTAINS("point 3 (110.0, 70.0)", r.out.c_str());
  STRCMP_CONTAINS("<- disagrees with the others", r.out.c_str());
  STRCMP_CONTAINS("1 point(s) disagree with the others: not written", r.err.c_str());
  STRCMP_EQUAL(before.c_str(), read_file(rig.config).c_str());
}

TEST(SketchCalibrateTeach, CollinearOrTooFewPointsAreRefusedBeforeAnythingMoves) {
  Rig rig;
  rig.write(script(rig.setup, truth_of(rig.setup.robot), 0.0));
  const ProcessResult line = rig.teach({"--at", "0.02,0.02", "--at", "0.04,0.021", "--at",
                                        "0.06,0.02", "--at", "0.08,0.022", "--at", "0.10,0.02"});
  LONGS_EQUAL(1, line.exit_code);
  STRCMP_CONTAINS("refused: the points are collinear", line.err.c_str());
  CHECK(line.out.empty());  // nothing connected
  const ProcessResult few =
      rig.teach({"--at", "0.02,0.02", "--at", "0.08,0.02", "--at", "0.05,0.07"});
  LONGS_EQUAL(1, few.exit_code);
  STRCMP_CONTAINS("refused: needs at least 5 points; got 3", few.err.c_str());
  const ProcessResult bad = rig.teach({"--at", "2cm"});
  LONGS_EQUAL(2, bad.exit_code);
}

TEST(SketchCalibrateTeach, OverLolaTheBodyWithWeightIsTaughtAtLowStiffness) {
  // The NAO V6 set-up against sketch-lola-sim, its joints moved by the hand-guide script: the
  // backend's whole lifecycle (connect, the stiffness ramp, the soft hold at 0.3, the ramp
  // down), on the real clock.
  const std::string dir = temp_dir("teach-lola");
  const std::string socket = "/tmp/sketchbot-teach-" + std::to_string(::getpid());
  std::string cfg = read_file(source("config/nao-v6.yaml"));
  const std::string line = "lola_socket: /tmp/robocup ";
  cfg.replace(cfg.find(line), line.size(), "lola_socket: " + socket + " ");
  std::ofstream(dir + "/robot.yaml") << cfg;
  // The teach-in's loop (SCHED_FIFO 50, as the set-up says) and LoLA's side (60) as on the
  // robot where the test is root; memory locked where it can be.
  const std::string config = realtime_setup(dir + "/robot.yaml", dir);
  config::Diagnostics d(config);
  const auto setup = hal::backends::load_setup(config, d);
  CHECK_TEXT(setup.has_value(), d.format_all().c_str());
  const Truth truth = truth_of(setup->robot);
  std::ofstream(dir + "/guide.csv") << script(*setup, truth, 0.0002, -1, 4.0);
  const std::string err = dir + "/sim.err";
  std::vector<std::string> sim_args = {
      "--socket",         socket,         "--config", config, "--once", "--hand-guide",
      dir + "/guide.csv", "--hand-noise", "0.0002"};
  for (const std::string& a : realtime_sim_args()) sim_args.push_back(a);
  Background sim(bin("sketch-lola-sim"), sim_args, "", err);
  CHECK(sim.started());
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (read_file(err).find("ready") == std::string::npos &&
         std::chrono::steady_clock::now() < end) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  const ProcessResult r =
      run_process(bin("sketch-calibrate"), {"teach", "--config", config, "--auto"});
  LONGS_EQUAL(0, sim.wait());
  LONGS_EQUAL_TEXT(0, r.exit_code, (r.out + r.err).c_str());
  STRCMP_CONTAINS("the servos held soft at stiffness 0.30", r.out.c_str());
  // The printed block, against the truth at the region's corners.
  const std::size_t at = r.out.find("table_to_robot:");
  CHECK(at != std::string::npos);
  std::istringstream rows(r.out.substr(at));
  std::string skip;
  std::getline(rows, skip);
  std::array<std::array<double, 4>, 3> m{};
  for (auto& row : m) {
    std::string l;
    std::getline(rows, l);
    std::replace(l.begin(), l.end(), '[', ' ');
    std::replace(l.begin(), l.end(), ']', ' ');
    std::replace(l.begin(), l.end(), ',', ' ');
    std::istringstream full(l);
    std::string dash;
    full >> dash;  // the list's "-"
    for (double& x : row) full >> x;
  }
  double worst = 0;
  for (double x : {0.0, 0.12}) {
    for (double y : {0.0, 0.08}) {
      Eigen::Vector3d p;
      for (int k = 0; k < 3; ++k)
        p[k] = m[static_cast<std::size_t>(k)][0] * x + m[static_cast<std::size_t>(k)][1] * y +
               m[static_cast<std::size_t>(k)][3];
      worst = std::max(worst, (p - truth.robot(x, y, 0.0)).norm());
    }
  }
  UT_PRINT(("teach-in over LoLA: the taught map is at most " + std::to_string(worst * 1e3) +
            " mm from the truth at the region's corners")
               .c_str());
  CHECK(worst < 0.0008);
  std::filesystem::remove_all(dir);
}

TEST(SketchCalibrateTeach, AScriptWithANonFiniteValueOrAnUnknownJointIsRefusedNamingIt) {
  // Before, "nan" was read as an angle and a misspelt joint left that joint unmoved.
  Rig rig;
  rig.write("t_s,RShoulderPitch,RElbowRoll\n0.0,0.1,0.5\n1.0,nan,0.5\n");
  config::Diagnostics d(rig.config);
  CHECK(!hal::backends::load_setup(rig.config, d));
  STRCMP_CONTAINS("guide.csv:3: 'nan' is not a finite number", d.format_all().c_str());
  rig.write("t_s,RShoulderPitch,RElbowRol\n0.0,0.1,0.5\n1.0,0.2,0.5\n");
  config::Diagnostics e(rig.config);
  CHECK(!hal::backends::load_setup(rig.config, e));
  STRCMP_CONTAINS("guide.csv:1: 'RElbowRol' is not a joint of this set-up", e.format_all().c_str());
  STRCMP_CONTAINS("robot.yaml:", e.format_all().c_str());
}
