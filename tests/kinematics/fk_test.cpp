// Forward kinematics against the independent URDF chain.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <numbers>
#include <optional>
#include <random>

#include "kinematics/reference_chain.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/nao_geometry.hpp"

using namespace sketchbot::kinematics;
using sketchbot::test::urdf_tool_point;

namespace {

NaoJoints random_within_limits(std::mt19937_64& rng) {
  NaoJoints q;
  for (int i = 0; i < 5; ++i) {
    const auto& j = nao::kRightArmJoints[static_cast<std::size_t>(i)];
    q[i] = std::uniform_real_distribution<double>(j.min_rad, j.max_rad)(rng);
  }
  return q;
}

DrivenJoints driven(const NaoJoints& q) {
  return DrivenJoints(q[0], q[1], q[3]);
}

std::optional<ArmModel> model_with_pen(const Eigen::Vector3d& pen, double wrist_hold,
                                       ArmKind kind = ArmKind::reduced) {
  const ArmModel d = ArmModel::nao_default(kind);
  return ArmModel::make(kind, d.geometry, d.limits, wrist_hold, {pen.x(), pen.y(), pen.z()}).take();
}

}  // namespace

TEST_GROUP(Fk){};

TEST(Fk, FullChainMatchesTheUrdfChainOverTenThousandRandomJointVectors) {
  std::mt19937_64 rng(1);
  const ArmModel m = ArmModel::nao_default(ArmKind::full_5dof);
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const NaoJoints q = random_within_limits(rng);
    worst = std::max(worst, (fk_full(m, q) - urdf_tool_point(q)).norm());
  }
  CHECK(worst <= 1e-9);
}

TEST(Fk, FullChainWithAPenOffsetMatchesTheUrdfChain) {
  std::mt19937_64 rng(2);
  const Eigen::Vector3d pen(0.012, -0.020, 0.0);  // in the plane at RWristYaw = 0
  const auto m = model_with_pen(pen, 0.0, ArmKind::full_5dof);
  CHECK_TRUE(m.has_value());
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const NaoJoints q = random_within_limits(rng);
    worst = std::max(worst, (fk_full(*m, q) - urdf_tool_point(q, pen)).norm());
  }
  CHECK(worst <= 1e-9);
}

TEST(Fk, ExactReducedChainMatchesTheUrdfChainWithElbowYawAtZero) {
  std::mt19937_64 rng(3);
  const ArmModel m = ArmModel::nao_default();
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    NaoJoints q = random_within_limits(rng);
    q[2] = 0.0;  // RElbowYaw held at 0; RWristYaw stays random: it does not move the tool
    worst = std::max(worst, (fk_reduced(m, driven(q)) - urdf_tool_point(q)).norm());
  }
  CHECK(worst <= 1e-9);
}

TEST(Fk, ReducedChainWithAnInPlanePenMatchesTheUrdfChain) {
  std::mt19937_64 rng(4);
  // The NAOqi "RArm" point (HandOffsetZ below the axis) is in the plane only with the wrist
  // turned a quarter: then its offset lies along the forearm frame's y.
  const double wrist = std::numbers::pi / 2;
  const Eigen::Vector3d pen(0.010, 0.0, -nao::kHandOffsetZUrdf_m);
  const auto m = model_with_pen(pen, wrist);
  CHECK_TRUE(m.has_value());
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    NaoJoints q = random_within_limits(rng);
    q[2] = 0.0;
    q[4] = wrist;
    worst = std::max(worst, (fk_reduced(*m, driven(q)) - urdf_tool_point(q, pen)).norm());
  }
  CHECK(worst <= 1e-9);
}

TEST(Fk, ClosedFormReducedEqualsItsDhTable) {
  std::mt19937_64 rng(5);
  const auto m = model_with_pen({0.01, 0.02, 0}, 0.0);
  double worst = 0;
  for (int i = 0; i < 10000; ++i) {
    const DrivenJoints q = driven(random_within_limits(rng));
    worst = std::max(worst, (fk_reduced(*m, q) - m->reduced.tool_position(q)).norm());
  }
  CHECK(worst <= 1e-12);
}

TEST(Fk, ModelFkOfThe5DofKindUsesTheFullChainWithHeldJoints) {
  const ArmModel m = ArmModel::nao_default(ArmKind::full_5dof);
  const DrivenJoints q(0.3, -0.4, 0.9);
  const NaoJoints full = m.expand(q);
  DOUBLES_EQUAL(0.0, full[2], 0);
  CHECK((fk(m, q) - urdf_tool_point(full)).norm() <= 1e-12);
}

TEST(Fk, PaperLegacyModelIsOffByTwiceElbowOffsetTimesHalfRollSine) {
  // The paper folds ElbowOffsetY into the shoulder; exact only at RShoulderRoll = 0.
  std::mt19937_64 rng(6);
  const ArmModel paper = ArmModel::nao_default(ArmKind::reduced_paper);
  double worst = 0;
  for (int i = 0; i < 2000; ++i) {
    NaoJoints q = random_within_limits(rng);
    q[2] = 0;
    const double err = (fk_reduced(paper, driven(q)) - urdf_tool_point(q)).norm();
    DOUBLES_EQUAL(2 * 0.015 * std::abs(std::sin(q[1] / 2)), err, 1e-12);
    worst = std::max(worst, err);
  }
  NaoJoints q = NaoJoints::Zero();
  q[1] = nao::kRightArmJoints[1].min_rad;
  q[3] = 0.5;
  DOUBLES_EQUAL(0.0185, (fk_reduced(paper, driven(q)) - urdf_tool_point(q)).norm(), 1e-4);
  CHECK(worst > 0.017);
}
