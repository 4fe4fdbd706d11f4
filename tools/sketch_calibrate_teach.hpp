// sketch-calibrate teach: the table→robot calibration taught by hand (sketch_calibrate_teach.cpp).
#pragma once

#include <array>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/kinematics/calibration.hpp"

namespace sketchbot::tools {

/// Runs `sketch-calibrate teach` with the arguments after "teach"; returns the exit code.
int run_teach(std::span<const std::string_view> args);

// The teach-in's parts (sketch_calibrate_teach*.cpp).
namespace teach {

struct TeachOptions {
  std::string config_path, points_path, pairs_path, method_name = "lsq";
  std::vector<std::array<double, 2>> points;
  bool automatic = false, write = false, real = true;
  double stiffness = 0.3, still_s = 1.0, timeout_s = 300;
};

bool parse_xy(const std::string& s, std::array<double, 2>& out);

// The table points: --points' file, --at's, or the region's corners 10 mm in and its centre.
int load_points(TeachOptions& o, const config::RobotConfig& cfg);

// Each point against a rigid fit of the others (rigid whatever the fit: a table does not
// stretch, and an affine fit of the others bends to a bad point as readily as to a good one).
// The worst is flagged while it stands out (over 1 mm and 2.5 times the median), and the check
// runs again without it, as long as four points remain. Prints the residuals; returns how many
// points disagree, and the largest residual predicted by the others in `largest`.
int check_points(const TeachOptions& o, const std::vector<kinematics::CalibrationPair>& pairs,
                 const kinematics::CalibrationResult& r, double& largest);

// The calibration block (printed, or with --write put into the set-up) and --pairs' file.
int write_calibration(const TeachOptions& o, const std::vector<kinematics::CalibrationPair>& pairs,
                      const kinematics::CalibrationResult& r, double largest, int disagree);

}  // namespace teach

}  // namespace sketchbot::tools
