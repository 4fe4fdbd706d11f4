// Table → robot calibration: the paper's 4-point solve, least squares, rigid.
#include <CppUTest/TestHarness.h>

#include <Eigen/Geometry>
#include <random>

#include "sketchbot/kinematics/calibration.hpp"

using namespace sketchbot::kinematics;

namespace {

// A known table placement: rotated about all axes a little, as a real table would be.
AffineMap known_rigid() {
  AffineMap m;
  m.a = (Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()) *
         Eigen::AngleAxisd(0.05, Eigen::Vector3d::UnitX()) *
         Eigen::AngleAxisd(-0.04, Eigen::Vector3d::UnitY()))
            .toRotationMatrix();
  m.t = Eigen::Vector3d(0.07, -0.05, -0.04);
  return m;
}

// n pairs on a flat table (z = 0) over 15 x 10 cm, robot side = truth + Gaussian noise.
std::vector<CalibrationPair> flat_pairs(const AffineMap& truth, int n, double noise_m,
                                        unsigned seed) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> ux(0, 0.15), uy(0, 0.10);
  std::normal_distribution<double> nd(0, noise_m);
  std::vector<CalibrationPair> out;
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d t(ux(rng), uy(rng), 0.0);
    out.push_back({t, truth.apply(t) + Eigen::Vector3d(nd(rng), nd(rng), nd(rng))});
  }
  return out;
}

}  // namespace

TEST_GROUP(Calibration){};

TEST(Calibration, FourPointMethodReportsCoplanarTablePointsAsSingular) {
  const auto pairs = flat_pairs(known_rigid(), 4, 0.0, 1);
  const auto r = fit_four_point(pairs);
  CHECK(r.status == CalibrationStatus::singular);
  STRCMP_CONTAINS("coplanar", r.message.c_str());
}

TEST(Calibration, FourPointMethodSolvesFourSpatialPointsExactly) {
  AffineMap truth = known_rigid();
  truth.a(0, 1) += 0.1;  // any affine map, shear included
  std::vector<CalibrationPair> pairs;
  for (const Eigen::Vector3d& t : {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(0.15, 0, 0),
                                   Eigen::Vector3d(0, 0.1, 0), Eigen::Vector3d(0.05, 0.05, 0.03)}) {
    pairs.push_back({t, truth.apply(t)});
  }
  const auto r = fit_four_point(pairs);
  CHECK(r.status == CalibrationStatus::ok);
  CHECK((r.map.a - truth.a).norm() < 1e-10);
  CHECK((r.map.t - truth.t).norm() < 1e-12);
}

TEST(Calibration, FourPointNeedsExactlyFour) {
  const auto pairs = flat_pairs(known_rigid(), 5, 0.0, 2);
  CHECK(fit_four_point(pairs).status == CalibrationStatus::too_few_pairs);
}

TEST(Calibration, LeastSquaresRecoversAKnownTransformFromNoisyFlatTablePairs) {
  const AffineMap truth = known_rigid();
  const auto pairs = flat_pairs(truth, 60, 0.0005, 3);  // 60 samples, 0.5 mm noise
  const auto r = fit_lsq(pairs);
  CHECK(r.status == CalibrationStatus::ok);
  // Points on and near the table map to within ~0.5 mm.
  for (const Eigen::Vector3d& p : {Eigen::Vector3d(0.02, 0.02, 0), Eigen::Vector3d(0.13, 0.08, 0),
                                   Eigen::Vector3d(0.07, 0.05, 0.01)}) {
    CHECK((r.map.apply(p) - truth.apply(p)).norm() < 0.0005);
  }
  // The unobserved normal was completed to the truth's (a rigid map stays rigid).
  CHECK((r.map.a - truth.a).norm() < 0.01);
}

TEST(Calibration, LeastSquaresIsExactOnNoiseFreeSpatialData) {
  AffineMap truth = known_rigid();
  truth.a(2, 0) += 0.2;
  std::vector<CalibrationPair> pairs;
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  for (int i = 0; i < 10; ++i) {
    const Eigen::Vector3d t(u(rng), u(rng), u(rng));
    pairs.push_back({t, truth.apply(t)});
  }
  const auto r = fit_lsq(pairs);
  CHECK((r.map.a - truth.a).norm() < 1e-10);
  CHECK((r.map.t - truth.t).norm() < 1e-12);
}

TEST(Calibration, RigidFitRecoversTheRotation) {
  const AffineMap truth = known_rigid();
  const auto r = fit_rigid(flat_pairs(truth, 60, 0.0005, 5));
  CHECK(r.status == CalibrationStatus::ok);
  CHECK((r.map.a.transpose() * r.map.a - Eigen::Matrix3d::Identity()).norm() < 1e-12);
  DOUBLES_EQUAL(1.0, r.map.a.determinant(), 1e-12);
  CHECK((r.map.a - truth.a).norm() < 0.01);
  CHECK((r.map.t - truth.t).norm() < 0.001);
}

TEST(Calibration, CollinearPointsAreSingularForEveryMethod) {
  std::vector<CalibrationPair> pairs;
  for (int i = 0; i < 5; ++i) {
    const Eigen::Vector3d t(0.03 * i, 0.01 * i, 0);
    pairs.push_back({t, known_rigid().apply(t)});
  }
  CHECK(fit_lsq(pairs).status == CalibrationStatus::singular);
  CHECK(fit_rigid(pairs).status == CalibrationStatus::singular);
  pairs.pop_back();
  CHECK(fit_four_point(pairs).status == CalibrationStatus::singular);
}

// Table points on a tilted plane and on a tilted line: no coordinate is constant, so the rank
// must come from the points' directions, not from a zero row.
TEST(Calibration, TiltedPlanesAndLinesAreFoundInAnyOrientation) {
  const Eigen::Matrix3d tilt =
      (Eigen::AngleAxisd(0.7, Eigen::Vector3d(1, 2, 3).normalized())).toRotationMatrix();
  AffineMap truth = known_rigid();
  truth.a(0, 1) += 0.1;
  std::vector<CalibrationPair> plane;
  for (const auto& p : flat_pairs(AffineMap{}, 12, 0.0, 7)) {
    const Eigen::Vector3d t = tilt * p.table_m + Eigen::Vector3d(0.2, -0.1, 0.05);
    plane.push_back({t, truth.apply(t)});
  }
  std::vector<CalibrationPair> four(plane.begin(), plane.begin() + 4);
  CHECK(fit_four_point(four).status == CalibrationStatus::singular);
  const auto r = fit_lsq(plane);
  CHECK(r.status == CalibrationStatus::ok);
  // Exact in the plane; off it, the completed normal is the best the data allows.
  for (const auto& p : plane) CHECK((r.map.apply(p.table_m) - p.robot_m).norm() < 1e-12);
  CHECK(fit_rigid(plane).status == CalibrationStatus::ok);
  std::vector<CalibrationPair> line;
  for (int i = 0; i < 6; ++i) {
    const Eigen::Vector3d t =
        Eigen::Vector3d(0.1, 0.02, 0.03) + i * Eigen::Vector3d(0.013, -0.007, 0.011);
    line.push_back({t, truth.apply(t)});
  }
  CHECK(fit_lsq(line).status == CalibrationStatus::singular);
  CHECK(fit_rigid(line).status == CalibrationStatus::singular);
  // One point a micrometre off the plane is a spatial set again.
  four[3].table_m += 1e-6 * tilt.col(2);
  CHECK(fit_four_point(four).status == CalibrationStatus::ok);
}

TEST(Calibration, NonFiniteAndTooFew) {
  auto pairs = flat_pairs(known_rigid(), 6, 0.0, 6);
  pairs[2].robot_m.x() = NAN;
  CHECK(fit_lsq(pairs).status == CalibrationStatus::non_finite_input);
  CHECK(fit_rigid(pairs).status == CalibrationStatus::non_finite_input);
  pairs.resize(3);
  CHECK(fit_lsq(pairs).status == CalibrationStatus::too_few_pairs);
  pairs.resize(2);
  CHECK(fit_rigid(pairs).status == CalibrationStatus::too_few_pairs);
}

TEST(Calibration, ResidualStatisticsPerAxis) {
  // Residuals +1, -1, +3 mm along x only: mean 1, MSE 11/3, variance 8/3 (mm²).
  std::vector<CalibrationPair> pairs = {
      {Eigen::Vector3d(0, 0, 0), Eigen::Vector3d(-0.001, 0, 0)},
      {Eigen::Vector3d(1, 0, 0), Eigen::Vector3d(1.001, 0, 0)},
      {Eigen::Vector3d(2, 0, 0), Eigen::Vector3d(1.997, 0, 0)},
  };
  const ResidualStats s = residuals(AffineMap{}, pairs);
  LONGS_EQUAL(3, s.count);
  DOUBLES_EQUAL(0.001, s.mean.x(), 1e-15);
  DOUBLES_EQUAL(11.0 / 3 * 1e-6, s.mse.x(), 1e-15);
  DOUBLES_EQUAL(8.0 / 3 * 1e-6, s.variance.x(), 1e-15);
  DOUBLES_EQUAL(0.0, s.mse.y(), 0);
  DOUBLES_EQUAL(0.003, s.max_error_m, 1e-15);
}

TEST(Calibration, LeaveOneOutSeesTheNoise) {
  const double noise = 0.0005;
  const auto pairs = flat_pairs(known_rigid(), 60, noise, 7);
  for (auto method : {CalibrationMethod::lsq, CalibrationMethod::rigid}) {
    const CrossValidation cv = leave_one_out(method, pairs);
    CHECK(cv.status == CalibrationStatus::ok);
    LONGS_EQUAL(60, cv.stats.count);
    for (int k = 0; k < 3; ++k) {
      // Held-out MSE is about the noise variance (slightly above: the fit did not see the pair).
      CHECK(cv.stats.mse[k] > 0.5 * noise * noise && cv.stats.mse[k] < 2.0 * noise * noise);
    }
  }
  CHECK(leave_one_out(CalibrationMethod::four_point, pairs).status ==
        CalibrationStatus::too_few_pairs);
}
