#include "sketchbot/kinematics/calibration.hpp"

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>

namespace sketchbot::kinematics {
namespace {

// Relative singular-value threshold below which a direction of the table points counts as
// absent (coplanar: the third; collinear: the second).
constexpr double kRankTolerance = 1e-9;

bool finite(std::span<const CalibrationPair> pairs) {
  for (const auto& p : pairs) {
    if (!p.table_m.allFinite() || !p.robot_m.allFinite()) return false;
  }
  return true;
}

CalibrationResult failure(CalibrationStatus s, std::string m) {
  CalibrationResult r;
  r.status = s;
  r.message = std::move(m);
  return r;
}

struct Centered {
  Eigen::Vector3d table_mean, robot_mean;
  Eigen::Matrix3Xd table, robot;  // centred columns
};

Centered center(std::span<const CalibrationPair> pairs) {
  Centered c;
  const auto n = static_cast<Eigen::Index>(pairs.size());
  c.table.resize(3, n);
  c.robot.resize(3, n);
  for (Eigen::Index i = 0; i < n; ++i) {
    c.table.col(i) = pairs[static_cast<std::size_t>(i)].table_m;
    c.robot.col(i) = pairs[static_cast<std::size_t>(i)].robot_m;
  }
  c.table_mean = c.table.rowwise().mean();
  c.robot_mean = c.robot.rowwise().mean();
  c.table.colwise() -= c.table_mean;
  c.robot.colwise() -= c.robot_mean;
  return c;
}

// The centred table points' directions and spreads: the left singular vectors and values of
// their 3xN matrix C. C = L*Q with L lower-triangular 3x3 and Q's rows orthonormal (modified
// Gram-Schmidt, two passes), so C's are L's, and only a fixed-size 3x3 SVD is needed. (Eigen's
// SVD of a 3xN matrix gives the same through a QR of its own, and took 30 to 100 s to compile.)
struct Directions {
  Eigen::Matrix3d u;
  Eigen::Vector3d s;  // descending
};

Directions directions(const Eigen::Matrix3Xd& c) {
  Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
  Eigen::Matrix3Xd q = c;
  for (int i = 0; i < 3; ++i) {
    const double before = q.row(i).norm();
    for (int pass = 0; pass < 2; ++pass) {
      for (int j = 0; j < i; ++j) {
        const double r = q.row(j).dot(q.row(i));
        l(i, j) += r;
        q.row(i) -= r * q.row(j);
      }
    }
    const double rest = q.row(i).norm();
    l(i, i) = rest;
    // What is left of a row that lay in the others' span is rounding: it is not a direction.
    if (rest > 1e-12 * before) {
      q.row(i) /= rest;
    } else {
      q.row(i).setZero();
    }
  }
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(l, Eigen::ComputeFullU);
  return {svd.matrixU(), svd.singularValues()};
}

// Rank of the centred table points: 3 spatial, 2 coplanar, 1 collinear, 0 coincident.
int spatial_rank(const Directions& d) {
  const Eigen::Vector3d& s = d.s;
  if (!(s[0] > 0)) return 0;
  int rank = 1;
  for (int i = 1; i < 3; ++i) rank += s[i] > kRankTolerance * s[0] ? 1 : 0;
  return rank;
}

}  // namespace

AffineMap AffineMap::from_rows(const std::array<std::array<double, 4>, 3>& rows) noexcept {
  AffineMap m;
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j)
      m.a(i, j) = rows[static_cast<std::size_t>(i)][static_cast<std::size_t>(j)];
    m.t[i] = rows[static_cast<std::size_t>(i)][3];
  }
  return m;
}

std::string_view to_string(CalibrationStatus s) noexcept {
  switch (s) {
    case CalibrationStatus::ok:
      return "ok";
    case CalibrationStatus::too_few_pairs:
      return "too_few_pairs";
    case CalibrationStatus::singular:
      return "singular";
    case CalibrationStatus::non_finite_input:
      return "non_finite_input";
  }
  return "?";
}

CalibrationResult fit_four_point(std::span<const CalibrationPair> pairs) {
  if (pairs.size() != 4) {
    return failure(
        CalibrationStatus::too_few_pairs,
        "the four-point method takes exactly 4 pairs, got " + std::to_string(pairs.size()));
  }
  if (!finite(pairs)) return failure(CalibrationStatus::non_finite_input, "non-finite point");
  // Paper eq. 9–14: [r1 r2 r3 r4] = H·T with T = [t1 t2 t3 t4; 1 1 1 1].
  Eigen::Matrix4d t;
  Eigen::Matrix<double, 3, 4> r;
  for (int i = 0; i < 4; ++i) {
    t.col(i) << pairs[static_cast<std::size_t>(i)].table_m, 1.0;
    r.col(i) = pairs[static_cast<std::size_t>(i)].robot_m;
  }
  // T is singular exactly when the four table points are coplanar. Judge that on the centred
  // points, relative to their spread, not on det(T), whose size depends on the units.
  const Centered c = center(pairs);
  if (spatial_rank(directions(c.table)) < 3) {
    return failure(CalibrationStatus::singular,
                   "the four table points are coplanar (as points on a flat table are): the "
                   "paper's 4x4 matrix is singular; use lsq or rigid with n >= 4 pairs");
  }
  const Eigen::Matrix<double, 3, 4> h = r * t.inverse();
  CalibrationResult res;
  res.map.a = h.leftCols<3>();
  res.map.t = h.col(3);
  return res;
}

CalibrationResult fit_lsq(std::span<const CalibrationPair> pairs) {
  if (pairs.size() < 4) {
    return failure(CalibrationStatus::too_few_pairs,
                   "lsq needs at least 4 pairs, got " + std::to_string(pairs.size()));
  }
  if (!finite(pairs)) return failure(CalibrationStatus::non_finite_input, "non-finite point");
  const Centered c = center(pairs);
  const Directions d = directions(c.table);
  const int rank = spatial_rank(d);
  if (rank < 2) {
    return failure(CalibrationStatus::singular,
                   "the table points are collinear or coincident: no plane to fit");
  }
  const Eigen::Matrix3d& u = d.u;
  // Least squares in the observed directions: A·u_k = (Rc·Tc^T·u_k) / σ_k² for observed k.
  Eigen::Matrix3d a = Eigen::Matrix3d::Zero();
  for (int k = 0; k < rank; ++k) {
    const double s = d.s[k];
    a += (c.robot * (c.table.transpose() * u.col(k))) / (s * s) * u.col(k).transpose();
  }
  if (rank == 2) {
    // Flat table: complete the unobserved normal direction.
    const Eigen::Vector3d a1 = a * u.col(0), a2 = a * u.col(1);
    const Eigen::Vector3d cross = a1.cross(a2);
    const double area = cross.norm();
    if (!(area > 0)) {
      return failure(CalibrationStatus::singular, "the robot points are collinear");
    }
    const Eigen::Vector3d n_table = u.col(0).cross(u.col(1));
    a += (cross / area * std::sqrt(area)) * n_table.transpose();
  }
  CalibrationResult res;
  res.map.a = a;
  res.map.t = c.robot_mean - a * c.table_mean;
  return res;
}

CalibrationResult fit_rigid(std::span<const CalibrationPair> pairs) {
  if (pairs.size() < 3) {
    return failure(CalibrationStatus::too_few_pairs,
                   "rigid needs at least 3 pairs, got " + std::to_string(pairs.size()));
  }
  if (!finite(pairs)) return failure(CalibrationStatus::non_finite_input, "non-finite point");
  const Centered c = center(pairs);
  if (spatial_rank(directions(c.table)) < 2) {
    return failure(CalibrationStatus::singular,
                   "the table points are collinear or coincident: rotation undetermined");
  }
  Eigen::Matrix3Xd src = c.table, dst = c.robot;
  src.colwise() += c.table_mean;
  dst.colwise() += c.robot_mean;
  const Eigen::Matrix4d t = Eigen::umeyama(src, dst, false);
  CalibrationResult res;
  res.map.a = t.topLeftCorner<3, 3>();
  res.map.t = t.topRightCorner<3, 1>();
  return res;
}

CalibrationResult fit(CalibrationMethod method, std::span<const CalibrationPair> pairs) {
  switch (method) {
    case CalibrationMethod::four_point:
      return fit_four_point(pairs);
    case CalibrationMethod::lsq:
      return fit_lsq(pairs);
    case CalibrationMethod::rigid:
      return fit_rigid(pairs);
  }
  return failure(CalibrationStatus::singular, "unknown method");
}

namespace {

// Statistics of residual vectors (predicted - measured).
ResidualStats stats_of(std::span<const Eigen::Vector3d> errors) {
  ResidualStats s;
  s.count = static_cast<int>(errors.size());
  if (errors.empty()) return s;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sq = Eigen::Vector3d::Zero();
  for (const auto& e : errors) {
    sum += e;
    sq += e.cwiseProduct(e);
    s.max_error_m = std::max(s.max_error_m, e.norm());
  }
  const double n = static_cast<double>(errors.size());
  s.mean = sum / n;
  s.mse = sq / n;
  s.variance = (s.mse - s.mean.cwiseProduct(s.mean)).cwiseMax(0.0);
  return s;
}

}  // namespace

ResidualStats residuals(const AffineMap& map, std::span<const CalibrationPair> pairs) {
  std::vector<Eigen::Vector3d> errors;
  for (const auto& p : pairs) errors.push_back(map.apply(p.table_m) - p.robot_m);
  return stats_of(errors);
}

CrossValidation leave_one_out(CalibrationMethod method, std::span<const CalibrationPair> pairs) {
  CrossValidation cv;
  if (method == CalibrationMethod::four_point) {
    cv.status = CalibrationStatus::too_few_pairs;
    cv.message = "the four-point method uses every pair: nothing is left to validate on";
    return cv;
  }
  std::vector<CalibrationPair> rest;
  std::vector<Eigen::Vector3d> errors;
  for (std::size_t i = 0; i < pairs.size(); ++i) {
    rest.clear();
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (k != i) rest.push_back(pairs[k]);
    }
    const CalibrationResult r = fit(method, rest);
    if (r.status != CalibrationStatus::ok) {
      cv.status = r.status;
      cv.message = "without pair " + std::to_string(i + 1) + ": " + r.message;
      return cv;
    }
    errors.push_back(r.map.apply(pairs[i].table_m) - pairs[i].robot_m);
  }
  cv.stats = stats_of(errors);
  return cv;
}

}  // namespace sketchbot::kinematics
