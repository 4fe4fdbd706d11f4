// Closed-form IK: round trips, every branch, every status, and the paper's printed θ2.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <limits>
#include <numbers>
#include <random>

#include "kinematics/reference_chain.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/ik.hpp"
#include "sketchbot/kinematics/nao_geometry.hpp"

using namespace sketchbot::kinematics;

namespace {

const ArmModel& model() {
  static const ArmModel m = ArmModel::nao_default();
  return m;
}

DrivenJoints random_driven(std::mt19937_64& rng) {
  DrivenJoints q;
  for (int i = 0; i < 3; ++i) {
    const auto& j =
        nao::kRightArmJoints[static_cast<std::size_t>(kDrivenIndex[static_cast<std::size_t>(i)])];
    q[i] = std::uniform_real_distribution<double>(j.min_rad, j.max_rad)(rng);
  }
  return q;
}

// The NAO geometry with every joint free over (-π, π]: all four branches become feasible.
std::optional<ArmModel> wide_limits_model() {
  std::array<JointLimits, 5> wide{};
  for (auto& l : wide) l = {-std::numbers::pi, std::numbers::pi};
  return ArmModel::make(ArmKind::reduced, model().geometry, wide, 0.0, {0, 0, 0}).take();
}

}  // namespace

TEST_GROUP(Ik){};

TEST(Ik, RoundTripOverADenseGridOfTheReachableWorkspace) {
  // A 5 mm grid over a box around the shoulder that holds the whole reachable shell.
  const Vec3 s = model().shoulder_m;
  const DrivenJoints seed(0, -0.3, 0.8);
  int solved = 0;
  double worst = 0;
  for (double x = -0.225; x <= 0.225; x += 0.005) {
    for (double y = -0.225; y <= 0.225; y += 0.005) {
      for (double z = -0.225; z <= 0.225; z += 0.005) {
        const Vec3 p = s + Vec3(x, y, z);
        DrivenJoints q;
        if (ik(model(), p, seed, q) != IkStatus::ok) continue;
        ++solved;
        worst = std::max(worst, (fk(model(), q) - p).norm());
      }
    }
  }
  CHECK(solved > 50000);
  CHECK(worst <= 1e-9);
}

TEST(Ik, RoundTripFromRandomJointsWithinLimits) {
  std::mt19937_64 rng(11);
  double worst_p = 0, worst_q = 0;
  for (int i = 0; i < 20000; ++i) {
    const DrivenJoints q0 = random_driven(rng);
    const Vec3 p = fk(model(), q0);
    DrivenJoints q;
    const IkStatus st = ik(model(), p, DrivenJoints::Zero(), q);
    if (st != IkStatus::ok) FAIL(std::string(to_string(st)).c_str());
    worst_p = std::max(worst_p, (fk(model(), q) - p).norm());
    worst_q = std::max(worst_q, (q - q0).cwiseAbs().maxCoeff());
  }
  CHECK(worst_p <= 1e-9);
  // Within the NAO limits the solution is unique, so IK returns the joints we started from.
  CHECK(worst_q <= 1e-7);
}

TEST(Ik, RoundTripWithAnInPlanePenOffsetAndWithThe5DofModel) {
  const ArmModel d = ArmModel::nao_default();
  for (auto kind : {ArmKind::reduced, ArmKind::full_5dof}) {
    // 25 mm along the forearm and 20 mm across it, in the plane: l2 and γ both change.
    const auto m = ArmModel::make(kind, d.geometry, d.limits, 0.0, {0.025, 0.020, 0.0});
    CHECK_TRUE(m.ok());
    CHECK(m->gamma_rad > 0.1);
    std::mt19937_64 rng(15);
    double worst = 0;
    int solved = 0;
    for (int i = 0; i < 5000; ++i) {
      const Vec3 p = fk(*m, random_driven(rng));  // the model's own FK: full chain for 5dof
      DrivenJoints q;
      // The joints p came from are within the limits, so IK must succeed.
      if (ik(*m, p, DrivenJoints::Zero(), q) != IkStatus::ok) continue;
      ++solved;
      worst = std::max(worst, (fk(*m, q) - p).norm());
      worst = std::max(
          worst,
          (sketchbot::test::urdf_tool_point(m->expand(q), Vec3(0.025, 0.020, 0)) - p).norm());
    }
    LONGS_EQUAL(5000, solved);
    CHECK(worst <= 1e-9);
  }
}

TEST(Ik, WithinNaoLimitsExactlyOneBranchIsFeasible) {
  std::mt19937_64 rng(12);
  for (int i = 0; i < 5000; ++i) {
    const Vec3 p = fk(model(), random_driven(rng));
    IkSolutions all;
    LONGS_EQUAL(static_cast<int>(IkStatus::ok), static_cast<int>(ik_all(model(), p, all)));
    LONGS_EQUAL(4, all.count);
    int feasible = 0;
    for (const auto& b : all.branch) {
      if (!b.within_limits) continue;
      ++feasible;
      LONGS_EQUAL(1, b.shoulder);
      LONGS_EQUAL(1, b.elbow);
    }
    LONGS_EQUAL(1, feasible);
  }
}

TEST(Ik, EveryBranchReproducesTheTargetWhetherFeasibleOrNot) {
  const Vec3 p = fk(model(), DrivenJoints(0.4, -0.5, 1.0));
  IkSolutions all;
  ik_all(model(), p, all);
  for (const auto& b : all.branch) CHECK((fk_reduced(model(), b.q) - p).norm() <= 1e-12);
}

TEST(Ik, WithWideLimitsTheSeedPicksTheBranchEvenFromManyTurnsAway) {
  const auto m = wide_limits_model();
  const Vec3 p = fk(*m, DrivenJoints(0.4, -0.5, 1.0));
  IkSolutions all;
  ik_all(*m, p, all);
  // A seed near each branch, and one 20 turns away (beyond the two-step wrap).
  for (double offset : {0.01, 40 * std::numbers::pi}) {
    for (const auto& b : all.branch) {
      CHECK_TRUE(b.within_limits);
      DrivenJoints q;
      CHECK(ik(*m, p, b.q + DrivenJoints::Constant(offset), q) == IkStatus::ok);
      CHECK((q - b.q).norm() <= 1e-9);
    }
  }
}

TEST(Ik, ReachableShellIsFrom146p3To218p9Millimetres) {
  const Vec3 s = model().shoulder_m;
  double lo = 1, hi = 0;
  std::mt19937_64 rng(13);
  for (int i = 0; i < 20000; ++i) {
    const double r = (fk(model(), random_driven(rng)) - s).norm();
    lo = std::min(lo, r);
    hi = std::max(hi, r);
  }
  // At the elbow-roll limits exactly:
  const double r_min =
      (fk(model(), DrivenJoints(0, -0.5, nao::kRightArmJoints[3].max_rad)) - s).norm();
  const double r_max =
      (fk(model(), DrivenJoints(0, -0.5, nao::kRightArmJoints[3].min_rad)) - s).norm();
  DOUBLES_EQUAL(0.1463, r_min, 5e-5);
  DOUBLES_EQUAL(0.2189, r_max, 5e-5);
  CHECK(lo >= r_min - 1e-12 && hi <= r_max + 1e-12);
}

TEST(Ik, StatusOk) {
  DrivenJoints q;
  CHECK(ik(model(), fk(model(), DrivenJoints(0.5, -0.3, 0.8)), DrivenJoints::Zero(), q) ==
        IkStatus::ok);
}

TEST(Ik, StatusOutOfReach) {
  DrivenJoints q(7, 7, 7);
  const DrivenJoints before = q;
  CHECK(ik(model(), model().shoulder_m + Vec3(0.30, 0, 0), DrivenJoints::Zero(), q) ==
        IkStatus::out_of_reach);
  CHECK(q == before);  // untouched on failure
  CHECK(ik(model(), model().shoulder_m + Vec3(0.005, 0, 0), DrivenJoints::Zero(), q) ==
        IkStatus::out_of_reach);  // nearer than |l1 - l2| = 7.6 mm
}

TEST(Ik, StatusOutsideLimits) {
  // Reachable (0.15 m from the shoulder) but to the robot's left, where RShoulderRoll cannot go.
  const Vec3 p = model().shoulder_m + Vec3(0.05, 0.14, 0);
  DrivenJoints q;
  CHECK(ik(model(), p, DrivenJoints::Zero(), q) == IkStatus::outside_limits);
  IkSolutions all;
  CHECK(ik_all(model(), p, all) == IkStatus::outside_limits);
  LONGS_EQUAL(4, all.count);
}

TEST(Ik, StatusSingularOnTheShoulderPitchAxis) {
  DrivenJoints q;
  CHECK(ik(model(), model().shoulder_m + Vec3(0, -0.18, 0), DrivenJoints::Zero(), q) ==
        IkStatus::singular);
}

TEST(Ik, StatusSingularAtFullStretch) {
  const double reach = model().l1_m + model().l2_m;
  DrivenJoints q;
  CHECK(ik(model(), model().shoulder_m + Vec3(reach, 0, 0), DrivenJoints::Zero(), q) ==
        IkStatus::singular);
}

TEST(Ik, StatusNonFiniteInput) {
  DrivenJoints q;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(ik(model(), Vec3(nan, 0, 0), DrivenJoints::Zero(), q) == IkStatus::non_finite_input);
  CHECK(ik(model(), Vec3(0.1, -0.1, std::numeric_limits<double>::infinity()), DrivenJoints::Zero(),
           q) == IkStatus::non_finite_input);
  CHECK(ik(model(), fk(model(), DrivenJoints(0.5, -0.3, 0.8)), DrivenJoints(nan, 0, 0), q) ==
        IkStatus::non_finite_input);
}

TEST(Ik, StatusNamesAndMessagesComeFromOneTable) {
  STRCMP_EQUAL("ok", std::string(to_string(IkStatus::ok)).c_str());
  STRCMP_EQUAL("out_of_reach", std::string(to_string(IkStatus::out_of_reach)).c_str());
  STRCMP_EQUAL("outside_limits", std::string(to_string(IkStatus::outside_limits)).c_str());
  STRCMP_EQUAL("singular", std::string(to_string(IkStatus::singular)).c_str());
  STRCMP_EQUAL("non_finite_input", std::string(to_string(IkStatus::non_finite_input)).c_str());
  for (std::size_t i = 0; i < kIkStatusCount; ++i) {
    CHECK_FALSE(message(static_cast<IkStatus>(i)).empty());
  }
}

// The paper prints θ2 from sin(θ2 + α) = -Pz / r with α = atan2(k2, k1). That identity holds
// only with r = sqrt(k1² + k2²) = |P|. This is the printed IK with our reading of its r (the
// square root dropped: r = k1² + k2², not homogeneous in length, so it depends on the unit);
// the exact misprint aside, only r = |P| gives a round trip — which the last check pins down.
namespace {
struct PaperIk {
  double t1, t2, t3;
  bool nan;
};
PaperIk paper_printed_ik(const Vec3& pb, double l1, double l2, bool true_r) {
  const double px = pb.x(), py = pb.y(), pz = pb.z();
  const double c3 = (px * px + py * py + pz * pz - l1 * l1 - l2 * l2) / (2 * l1 * l2);
  const double s3 = std::sqrt(1 - c3 * c3);
  const double k1 = l1 + l2 * c3, k2 = l2 * s3;
  const double r = true_r ? std::hypot(k1, k2) : k1 * k1 + k2 * k2;
  const double t2 = std::asin(-pz / r) - std::atan2(k2, k1);
  return {std::atan2(py, px), t2, std::atan2(s3, c3), std::isnan(t2)};
}
// FK of Table 2 in the chain's base frame.
Vec3 table2_fk(double t1, double t2, double t3, double l1, double l2) {
  const double k = l1 * std::cos(t2) + l2 * std::cos(t2 + t3);
  return {k * std::cos(t1), k * std::sin(t1), -(l1 * std::sin(t2) + l2 * std::sin(t2 + t3))};
}
}  // namespace

TEST(Ik, ThePapersPrintedTheta2FormulaFails) {
  std::mt19937_64 rng(14);
  const double l1 = model().l1_m, l2 = model().l2_m;
  int nan_m = 0, n = 0;
  double worst_cm = 0, worst_true_r = 0;
  for (int i = 0; i < 5000; ++i) {
    const DrivenJoints q = random_driven(rng);
    const double t1 = -q[0], t2 = q[1] + model().delta_rad, t3 = q[2] - model().delta_rad;
    const Vec3 pb = table2_fk(t1, t2, t3, l1, l2);  // metres
    ++n;
    const PaperIk in_m = paper_printed_ik(pb, l1, l2, false);
    nan_m += in_m.nan ? 1 : 0;
    const PaperIk in_cm = paper_printed_ik(pb * 100, l1 * 100, l2 * 100, false);
    if (!in_cm.nan) {
      const Vec3 back = table2_fk(in_cm.t1, in_cm.t2, in_cm.t3, l1 * 100, l2 * 100) / 100;
      worst_cm = std::max(worst_cm, (back - pb).norm());
    }
    const PaperIk fixed = paper_printed_ik(pb, l1, l2, true);
    const Vec3 back = table2_fk(fixed.t1, fixed.t2, fixed.t3, l1, l2);
    worst_true_r = std::max(worst_true_r, (back - pb).norm());
  }
  CHECK(nan_m > n / 2);        // in metres most targets give NaN
  CHECK(worst_cm > 0.1);       // in centimetres the hand lands more than 10 cm off
  CHECK(worst_true_r < 1e-9);  // with r = |P| the same structure is right
}
