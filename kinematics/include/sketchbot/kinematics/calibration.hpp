// Table → robot calibration (paper eq. 9–14) from pairs of points measured in both frames.
//
// The result maps a table point to the robot (torso) frame: p_robot = A·p_table + t.
//   four_point  the paper's exact solve: H = [r1..r4]·[t1..t4; 1 1 1 1]^-1. The 4×4 matrix is
//               singular when the four table points are coplanar — as points on a flat table
//               are — and that is reported, not inverted.
//   lsq         least-squares affine fit over n ≥ 4 pairs. For coplanar table points (a flat
//               table) the direction normal to the table is not observed; it is completed so
//               that the table normal maps to the mapped plane's normal, scaled by the plane's
//               mean scale (a rotation when the data are rigid).
//   rigid       rotation + translation only (Umeyama/Kabsch via Eigen::umeyama), n ≥ 3
//               non-collinear points; cannot shear or scale.
// Start-up code (dynamic sizes, may allocate); applying the map is real-time safe.
#pragma once

#include <Eigen/Core>
#include <span>
#include <string>
#include <vector>

#include "sketchbot/kinematics/model_types.hpp"

namespace sketchbot::kinematics {

struct CalibrationPair {
  Eigen::Vector3d table_m;
  Eigen::Vector3d robot_m;
};

struct AffineMap {
  Eigen::Matrix3d a = Eigen::Matrix3d::Identity();
  Eigen::Vector3d t = Eigen::Vector3d::Zero();
  [[nodiscard]] Eigen::Vector3d apply(const Eigen::Vector3d& p) const noexcept { return a * p + t; }
  /// From 3×4 rows [a b c t].
  static AffineMap from_rows(const std::array<std::array<double, 4>, 3>& rows) noexcept;
};

enum class CalibrationStatus { ok, too_few_pairs, singular, non_finite_input };
std::string_view to_string(CalibrationStatus s) noexcept;

struct CalibrationResult {
  CalibrationStatus status = CalibrationStatus::ok;
  AffineMap map;
  std::string message;  ///< why, when status is not ok
};

CalibrationResult fit_four_point(std::span<const CalibrationPair> pairs);
CalibrationResult fit_lsq(std::span<const CalibrationPair> pairs);
CalibrationResult fit_rigid(std::span<const CalibrationPair> pairs);
CalibrationResult fit(CalibrationMethod method, std::span<const CalibrationPair> pairs);

/// Per-axis residual statistics of predicted − measured robot points (paper Table 3).
struct ResidualStats {
  int count = 0;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  Eigen::Vector3d mse = Eigen::Vector3d::Zero();       ///< mean of squared residuals
  Eigen::Vector3d variance = Eigen::Vector3d::Zero();  ///< population variance of residuals
  double max_error_m = 0;                              ///< largest residual norm
};

/// Residuals of `map` on `pairs` (use pairs the fit did not see).
ResidualStats residuals(const AffineMap& map, std::span<const CalibrationPair> pairs);

/// Leave-one-out: each pair predicted by a fit of all the others. The four-point method has no
/// spare pair, so it cannot be cross-validated this way (status too_few_pairs).
struct CrossValidation {
  CalibrationStatus status = CalibrationStatus::ok;
  std::string message;
  ResidualStats stats;
};
CrossValidation leave_one_out(CalibrationMethod method, std::span<const CalibrationPair> pairs);

}  // namespace sketchbot::kinematics
