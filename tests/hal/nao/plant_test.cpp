// The simulated NAO body (hal/nao/sim/plant.hpp): gravity against a hand computation, an arm
// that falls when limp and sags at low stiffness, the table that stops the pen, and motors that
// heat up holding the arm out and cool when it rests.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>

#include "sketchbot/hal/nao/arm_gravity.hpp"
#include "sketchbot/hal/nao/sim/plant.hpp"

using namespace sketchbot::hal::nao;
using namespace sketchbot::hal::nao::sim;

namespace {

constexpr double kTick = 0.012;

std::size_t at(const char* name) {
  return static_cast<std::size_t>(joint_index(name));
}

struct Arm {
  explicit Arm(PlantOptions o = PlantOptions::nao()) : options(o), plant(options) {}
  // Commands every joint at `q` (NAO order) with stiffness s on the arm, for `seconds`.
  void hold(double s, double seconds) {
    std::array<float, kJointCount> stiff{};
    for (std::size_t k : Plant::arm_index()) stiff[k] = static_cast<float>(s);
    const int n = static_cast<int>(std::lround(seconds / kTick));
    for (int i = 0; i < n; ++i) {
      plant.command(target, stiff);
      plant.step(kTick);
    }
  }
  PlantOptions options;
  Plant plant;
  std::array<float, kJointCount> target{};
};

// The arm held straight forward (every arm joint at 0), from the starting pose's options.
PlantOptions straight_forward() {
  PlantOptions o = PlantOptions::nao();
  for (std::size_t k : Plant::arm_index()) o.initial_rad[k] = 0.0;
  o.initial_rad[at("RElbowRoll")] = 0.0349066;  // its lower limit: as straight as it goes
  return o;
}

}  // namespace

TEST_GROUP(Plant){};

TEST(Plant, GravityOnTheShoulderMatchesAHandSum) {
  // Straight forward, horizontal: the shoulder pitch carries g·Σ m·x of everything outboard
  // (+ about y lowers the arm). x of each centre of mass from the URDF, by hand.
  PlantOptions o = straight_forward();
  o.initial_rad[at("RElbowRoll")] = 0.0;
  o.min_rad[at("RElbowRoll")] = 0.0;
  const Plant p(o);
  const double pen = o.arm.pen_mass_kg;
  const double sum = 0.09304 * -0.00165 + 0.15777 * 0.02455 + 0.06483 * (0.105 - 0.02744) +
                     0.07761 * (0.105 + 0.02556) + 0.18533 * (0.105 + 0.05595 + 0.03434) +
                     pen * (0.105 + 0.05595 + 0.05775);
  DOUBLES_EQUAL(9.81 * sum, p.gravity_torque_nm(at("RShoulderPitch")), 1e-9);
  // The elbow roll's axis is vertical there: gravity does not turn it.
  DOUBLES_EQUAL(0.0, p.gravity_torque_nm(at("RElbowRoll")), 1e-9);
  // Hanging straight down (pitch π/2), only the centres' small z offsets (now along x) pull.
  o.initial_rad[at("RShoulderPitch")] = std::numbers::pi / 2;
  const double z_sum = 0.09304 * 0.00014 + 0.15777 * 0.0033 - 0.06483 * 0.00014 +
                       0.07761 * 0.00076 + 0.18533 * 0.00308;
  DOUBLES_EQUAL(9.81 * z_sum, Plant(o).gravity_torque_nm(at("RShoulderPitch")), 1e-9);
}

TEST(Plant, AStiffArmHoldsAndALimpArmFalls) {
  Arm a(straight_forward());
  for (std::size_t k : Plant::arm_index())
    a.target[k] = static_cast<float>(a.options.initial_rad[k]);
  a.hold(1.0, 1.0);
  const std::size_t pitch = at("RShoulderPitch");
  // Held at full stiffness: the servo's gain leaves a small sag (the gravity torque over kp).
  const double sag = a.plant.position()[pitch];
  CHECK(sag > 0.005);
  CHECK(sag < 0.06);
  const double z0 = a.plant.tool_point_m()[2];
  a.hold(0.0, 1.0);                        // limp: stiffness 0 is no torque at all
  CHECK(a.plant.position()[pitch] > 1.2);  // it swung down, towards hanging
  CHECK(a.plant.tool_point_m()[2] < z0 - 0.12);
}

TEST(Plant, LowStiffnessSagsUnderTheArmsWeight) {
  // At 0.2 the shoulder has 0.27 N·m, less than the ~0.55 N·m its straight arm weighs: it
  // sinks until the weight's lever is short enough (about where cos(pitch) = 0.27/0.55).
  Arm a(straight_forward());
  for (std::size_t k : Plant::arm_index())
    a.target[k] = static_cast<float>(a.options.initial_rad[k]);
  const std::size_t pitch = at("RShoulderPitch");
  const double g0 = a.plant.gravity_torque_nm(pitch);
  a.hold(0.2, 2.0);
  const double q = a.plant.position()[pitch];
  const double limit = 0.2 * a.options.arm.stall_nm[0];
  CHECK(q > 0.5);
  CHECK(q < 1.5);
  // Settled where the torque limit holds the weight (within the gear's friction).
  CHECK(std::abs(a.plant.gravity_torque_nm(pitch) - limit) < 0.06);
  CHECK(g0 > limit);
  // At 0.8 the same arm stays within a few degrees.
  Arm b(straight_forward());
  b.target = a.target;
  b.hold(0.8, 2.0);
  CHECK(b.plant.position()[pitch] < 0.06);
}

TEST(Plant, TheTableStopsAFallingPen) {
  PlantOptions o = PlantOptions::nao();
  o.initial_rad[at("RShoulderPitch")] = 0.5;
  o.initial_rad[at("RShoulderRoll")] = -0.3;
  o.initial_rad[at("RElbowRoll")] = 0.8;
  const Plant start(o);
  const auto tip = start.tool_point_m();
  o.table.present = true;
  o.table.z_m = tip[2] - 0.02;  // 2 cm under the pen
  o.table.edge_x_m = tip[0] - 0.05;
  Arm a(o);
  for (std::size_t k : Plant::arm_index()) a.target[k] = static_cast<float>(o.initial_rad[k]);
  a.hold(0.0, 2.0);
  // It fell onto the paper and rests there: no deeper than the contact's give.
  const double z = a.plant.tool_point_m()[2];
  CHECK(z < o.table.z_m + 0.001);
  CHECK(z > o.table.z_m - 0.002);
  CHECK(a.plant.contact_force_n() > 0.5);
  CHECK(a.plant.max_strike_speed_m_s() > 0.1);  // a free fall of 2 cm and more
}

TEST(Plant, HoldingTheArmOutHeatsTheShoulderAndRestingCoolsIt) {
  Arm a(straight_forward());
  for (std::size_t k : Plant::arm_index())
    a.target[k] = static_cast<float>(a.options.initial_rad[k]);
  const std::size_t pitch = at("RShoulderPitch");
  // Straight forward is the heaviest pose (~0.55 N·m): hot within minutes, very hot later.
  double last = a.plant.temperature_c(pitch);
  bool rising = true;
  int first_hot = -1, first_very_hot = -1;
  for (int minute = 1; minute <= 10; ++minute) {
    a.hold(0.8, 60.0);
    const double t = a.plant.temperature_c(pitch);
    rising = rising && t > last;
    last = t;
    const int s = a.plant.temperature_status(pitch);
    if (s >= 1 && first_hot < 0) first_hot = minute;
    if (s >= 2 && first_very_hot < 0) first_very_hot = minute;
  }
  CHECK(rising);
  CHECK(a.plant.current_a(pitch) > 0.3);
  CHECK(first_hot >= 2);  // from the current alone, no fault injected
  CHECK(first_very_hot > first_hot);
  CHECK(a.plant.applied_stiffness(pitch) < 0.8f * 0.7f);  // the robot cut it by more than 30 %
  // Hanging at rest the shoulder carries nothing and cools.
  a.target[pitch] = static_cast<float>(std::numbers::pi / 2);
  a.hold(0.8, 600.0);
  CHECK(a.plant.temperature_c(pitch) < last - 5.0);
  CHECK_EQUAL(0, a.plant.temperature_status(pitch));
}

TEST(Plant, AnInjectedStatusStillCutsTheStiffness) {
  Arm a;
  const std::size_t elbow = at("RElbowRoll");
  a.plant.status[elbow] = 3;
  a.hold(1.0, 0.1);
  CHECK_EQUAL(3, a.plant.temperature_status(elbow));
  DOUBLES_EQUAL(0.0, a.plant.applied_stiffness(elbow), 1e-9);
}

TEST(Plant, TheBackendsGravityModelAgreesWithTheSimulatedBody) {
  // Three ways to the same torques: arm_gravity.hpp's moment sums (the feedforward's), the
  // plant's own Newton-Euler recursion (Eigen frames, read after one step from rest), and here
  // the principle of virtual work, τ_j = −∂V/∂q_j of the potential energy V = g·Σ m·z, by
  // central differences over a forward chain written again from the published geometry.
  std::uint32_t seed = 7;
  auto next = [&seed](double lo, double hi) {
    seed = seed * 1664525u + 1013904223u;
    return lo + (hi - lo) * static_cast<double>(seed >> 8) / static_cast<double>(1u << 24);
  };
  using Eigen::AngleAxisd;
  using Eigen::Matrix3d;
  using Eigen::Vector3d;
  auto energy = [](const std::array<double, kArmChain>& q, double pen_kg,
                   const std::array<double, 3>& tool) {
    // Shoulder at (0, −98, 100) mm; joint axes y, z, x, z, x; the elbow 105 mm out and 15 mm
    // in, the wrist 55.95 mm beyond it.
    const std::array<Vector3d, kArmChain> axes = {Vector3d::UnitY(), Vector3d::UnitZ(),
                                                  Vector3d::UnitX(), Vector3d::UnitZ(),
                                                  Vector3d::UnitX()};
    const std::array<Vector3d, kArmChain> offsets = {Vector3d::Zero(), Vector3d::Zero(),
                                                     Vector3d(0.105, -0.015, 0), Vector3d::Zero(),
                                                     Vector3d(0.05595, 0, 0)};
    Vector3d o(0, -0.098, 0.100);
    Matrix3d r = Matrix3d::Identity();
    double v = 0;
    for (std::size_t k = 0; k < kArmChain; ++k) {
      o += r * offsets[k];
      r = r * AngleAxisd(q[k], axes[k]).toRotationMatrix();
      const auto& c = kRightArmLinks[k].com_m;
      v += kRightArmLinks[k].mass_kg * 9.81 * (o + r * Vector3d(c[0], c[1], c[2])).z();
    }
    return v + pen_kg * 9.81 * (o + r * Vector3d(tool[0], tool[1], tool[2])).z();
  };
  double worst = 0;
  for (int trial = 0; trial < 200; ++trial) {
    PlantOptions o = PlantOptions::nao();
    std::array<double, kArmChain> q{};
    for (std::size_t c = 0; c < kArmChain; ++c) {
      const std::size_t k = Plant::arm_index()[c];
      q[c] = next(o.min_rad[k] + 0.01, o.max_rad[k] - 0.01);
      o.initial_rad[k] = q[c];
    }
    const auto tau = right_arm_gravity_nm(q, o.arm.pen_mass_kg, o.arm.tool_m);
    Plant p(o);
    std::array<float, kJointCount> target{}, stiff{};
    for (std::size_t c = 0; c < kArmChain; ++c)
      target[Plant::arm_index()[c]] = static_cast<float>(q[c]);
    p.command(target, stiff);
    p.step(kTick);  // its first substep's gravity is at the starting pose
    for (std::size_t c = 0; c < kArmChain; ++c) {
      constexpr double h = 1e-6;
      auto qp = q, qm = q;
      qp[c] += h;
      qm[c] -= h;
      const double virtual_work = -(energy(qp, o.arm.pen_mass_kg, o.arm.tool_m) -
                                    energy(qm, o.arm.pen_mass_kg, o.arm.tool_m)) /
                                  (2 * h);
      DOUBLES_EQUAL(virtual_work, tau[c], 1e-7);
      DOUBLES_EQUAL(virtual_work, p.gravity_torque_nm(Plant::arm_index()[c]), 1e-7);
      worst = std::max(worst, std::abs(virtual_work));
    }
  }
  CHECK(worst > 0.1);  // the poses load the joints: a torque of 0 everywhere would not pass
}
