// FK and IK never touch the heap (malloc interposed; see support/alloc_counter.hpp).
#include <CppUTest/TestHarness.h>

#include <random>
#include <vector>

#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/ik.hpp"
#include "support/alloc_counter.hpp"

using namespace sketchbot::kinematics;
using sketchbot::test::AllocationCounter;

TEST_GROUP(KinematicsAllocations){};

TEST(KinematicsAllocations, PositiveControlTheCounterCounts) {
  AllocationCounter counter;
  sketchbot::test::allocate_for_control(64);
  std::vector<int> v(100, 1);
  CHECK(counter.count() >= 2);
  CHECK(v[99] == 1);
}

TEST(KinematicsAllocations, FkAndIkAllocateNothingOverTenThousandCalls) {
  const ArmModel reduced = ArmModel::nao_default();
  const ArmModel full = ArmModel::nao_default(ArmKind::full_5dof);
  // Targets prepared before counting.
  std::mt19937_64 rng(21);
  std::uniform_real_distribution<double> u(-0.2, 0.2);
  std::vector<Vec3> targets;
  for (int i = 0; i < 10000; ++i)
    targets.push_back(reduced.shoulder_m + Vec3(u(rng), u(rng), u(rng)));
  double sink = 0;
  int ok = 0;
  {
    AllocationCounter counter;
    DrivenJoints seed = DrivenJoints::Zero();
    for (const Vec3& p : targets) {
      DrivenJoints q;
      IkSolutions all;
      ik_all(reduced, p, all);
      if (ik(reduced, p, seed, q) == IkStatus::ok) {
        ++ok;
        seed = q;
        sink += fk(reduced, q).x() + fk(full, q).y() + fk_full(full, full.expand(q)).z();
      }
    }
    LONGS_EQUAL(0, counter.count());
  }
  CHECK(ok > 100);
  CHECK(sink != 0);
}
