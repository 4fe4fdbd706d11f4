#include "sketchbot/hal/nao/sim/plant.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <Eigen/Dense>

#include "sketchbot/hal/nao/arm_gravity.hpp"

namespace sketchbot::hal::nao::sim {
namespace {

using Eigen::Matrix3d;
using Eigen::Vector3d;

Matrix3d rot(const Vector3d& axis, double a) {
  return Eigen::AngleAxisd(a, axis).toRotationMatrix();
}

// The right arm's links (arm_gravity.hpp: the NAO H25 V5 URDF's masses and centres of mass).
struct Link {
  double mass_kg;
  Vector3d com_m;
};
const std::array<Link, kArmJoints> kLinks = [] {
  std::array<Link, kArmJoints> l{};
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    const auto& c = kRightArmLinks[k].com_m;
    l[k] = {kRightArmLinks[k].mass_kg, Vector3d(c[0], c[1], c[2])};
  }
  return l;
}();

double sign(double x) {
  return x > 0 ? 1.0 : (x < 0 ? -1.0 : 0.0);
}

}  // namespace

// The chain at a pose: each joint's origin and axis, each link's centre of mass, the tool.
struct Plant::Kinematics {
  std::array<Vector3d, kArmJoints> origin, axis, com;
  Vector3d tool;

  Kinematics(const std::array<double, kArmJoints>& q, const ArmModel& a) {
    const Vector3d x = Vector3d::UnitX(), y = Vector3d::UnitY(), z = Vector3d::UnitZ();
    // RShoulderPitch at (0, -98, 100) mm about y; RShoulderRoll there about z; RElbowYaw at
    // (105, -15, 0) about x; RElbowRoll there about z; RWristYaw at (55.95, 0, 0) about x.
    Vector3d o(0.0, -0.098, 0.100);
    Matrix3d r = Matrix3d::Identity();
    const std::array<Vector3d, kArmJoints> local_axis = {y, z, x, z, x};
    const std::array<Vector3d, kArmJoints> offset = {Vector3d::Zero(), Vector3d::Zero(),
                                                     Vector3d(0.105, -0.015, 0.0), Vector3d::Zero(),
                                                     Vector3d(0.05595, 0.0, 0.0)};
    for (std::size_t k = 0; k < kArmJoints; ++k) {
      o += r * offset[k];
      origin[k] = o;
      axis[k] = r * local_axis[k];
      r = r * rot(local_axis[k], q[k]);
      com[k] = o + r * kLinks[k].com_m;
    }
    tool = o + r * Vector3d(a.tool_m[0], a.tool_m[1], a.tool_m[2]);
  }
};

PlantOptions PlantOptions::nao() {
  PlantOptions o;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    o.min_rad[i] = -2.0857;
    o.max_rad[i] = 2.0857;
    o.max_speed_rad_s[i] = 7.0;
  }
  auto set = [&](std::string_view name, double lo, double hi, double speed) {
    const auto i = static_cast<std::size_t>(joint_index(name));
    o.min_rad[i] = lo;
    o.max_rad[i] = hi;
    o.max_speed_rad_s[i] = speed;
  };
  // The right arm (V5 URDF; the same on V6) and hands.
  set("RShoulderPitch", -2.08567, 2.08567, 8.26797);
  set("RShoulderRoll", -1.32645, 0.314159, 7.19407);
  set("RElbowYaw", -2.08567, 2.08567, 8.26797);
  set("RElbowRoll", 0.0349066, 1.54462, 7.19407);
  set("RWristYaw", -1.82387, 1.82387, 24.6229);
  set("RHand", 0.0, 1.0, 8.33);
  set("LShoulderRoll", -0.314159, 1.32645, 7.19407);
  set("LElbowRoll", -1.54462, -0.0349066, 7.19407);
  set("LWristYaw", -1.82387, 1.82387, 24.6229);
  set("LHand", 0.0, 1.0, 8.33);
  // A seated NAO's right arm, bent in front of the body.
  o.initial_rad[static_cast<std::size_t>(joint_index("RShoulderPitch"))] = 1.0;
  o.initial_rad[static_cast<std::size_t>(joint_index("RShoulderRoll"))] = -0.3;
  o.initial_rad[static_cast<std::size_t>(joint_index("RElbowRoll"))] = 0.8;

  ArmModel& a = o.arm;
  // OFFICIAL: the V5 URDF's effort limits (N·m), taken as the stall torques.
  a.stall_nm = {1.329, 1.783, 1.547, 1.532, 0.4075};
  // ESTIMATES, not measured: reflected rotor inertia, gear friction (a limp NAO arm falls, so
  // the gears are back-drivable: friction well below the arm's gravity torque), and the servo
  // loop, which reaches its full torque at 0.1 rad of error and is damped at ζ ≈ 0.7.
  a.rotor_kgm2 = {2.0e-3, 2.0e-3, 1.5e-3, 1.5e-3, 2.0e-4};
  a.coulomb_nm = {0.04, 0.04, 0.03, 0.03, 0.01};
  a.viscous_nms = {0.02, 0.02, 0.015, 0.015, 0.003};
  const std::array<double, kArmJoints> nominal_inertia = {0.011, 0.011, 0.0018, 0.0035, 0.0003};
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    a.kp_nm_rad[k] = a.stall_nm[k] / 0.1;
    a.kd_nms_rad[k] = 2 * 0.7 * std::sqrt(a.kp_nm_rad[k] * nominal_inertia[k]);
  }
  // ESTIMATES: stall currents, the holding current (0.15 A at stiffness 1), winding resistance
  // and the thermal model. Drawing (about 0.3 N·m at the shoulder, stiffness 0.8) draws ~0.4 A
  // and settles ~20 K above ambient in a few thermal time constants: status 1 within a
  // 10-minute drawing, as B-Human warns of currents above ~300 mA heating the arm.
  a.stall_current_a = {1.3, 1.3, 1.1, 1.1, 0.6};
  return o;
}

const std::array<std::size_t, kArmJoints>& Plant::arm_index() noexcept {
  static const std::array<std::size_t, kArmJoints> k = {
      static_cast<std::size_t>(joint_index("RShoulderPitch")),
      static_cast<std::size_t>(joint_index("RShoulderRoll")),
      static_cast<std::size_t>(joint_index("RElbowYaw")),
      static_cast<std::size_t>(joint_index("RElbowRoll")),
      static_cast<std::size_t>(joint_index("RWristYaw"))};
  return k;
}

Plant::Plant(const PlantOptions& o) noexcept : o_(o), q_(o.initial_rad) {
  for (const core::GuideTrack& g : o_.guide) guided_ = guided_ || !g.empty();
  o_.delay_ticks = std::clamp(o_.delay_ticks, 0, static_cast<int>(ring_.size()) - 1);
  for (std::size_t i = 0; i < kJointCount; ++i) {
    pending_.position[i] = static_cast<float>(q_[i]);
  }
  active_ = pending_;
  for (Cmd& c : ring_) c = pending_;
  temp_c_ = o_.arm.initial_c;
  (void)arm_index();
  if (o_.arm.enabled) {  // the gravity torques at the start, before the first step
    std::array<double, kArmJoints> q{};
    for (std::size_t k = 0; k < kArmJoints; ++k) q[k] = q_[arm_index()[k]];
    gravity_ = right_arm_gravity_nm(q, o_.arm.pen_mass_kg, o_.arm.tool_m);
  }
}

void Plant::command(const std::array<float, kJointCount>& position,
                    const std::array<float, kJointCount>& stiffness) noexcept {
  pending_.position = position;
  pending_.stiffness = stiffness;
}

double Plant::heat_factor(std::size_t k) const noexcept {
  const ArmModel& a = o_.arm;
  const double t = temp_c_[k];
  if (t < a.hot_c) return 1.0;
  if (t < a.very_hot_c) return 1.0 - 0.3 * (t - a.hot_c) / (a.very_hot_c - a.hot_c);
  if (t < a.critical_c) return 0.7 * (1.0 - (t - a.very_hot_c) / (a.critical_c - a.very_hot_c));
  return 0.0;
}

int Plant::arm_slot(std::size_t i) const noexcept {
  if (!o_.arm.enabled) return -1;
  const auto& arm = arm_index();
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    if (arm[k] == i) return static_cast<int>(k);
  }
  return -1;
}

std::uint8_t Plant::temperature_status(std::size_t i) const noexcept {
  const int k = arm_slot(i);
  if (k < 0) return status[i];
  const double t = temp_c_[static_cast<std::size_t>(k)];
  const std::uint8_t thermal = t >= o_.arm.critical_c   ? 3
                               : t >= o_.arm.very_hot_c ? 2
                               : t >= o_.arm.hot_c      ? 1
                                                        : 0;
  return std::max(status[i], thermal);
}

double Plant::temperature_c(std::size_t i) const noexcept {
  const int k = arm_slot(i);
  return k >= 0 ? temp_c_[static_cast<std::size_t>(k)]
                : o_.arm.ambient_c + 15.0 * static_cast<double>(status[i]);
}

double Plant::current_a(std::size_t i) const noexcept {
  const int k = arm_slot(i);
  return k >= 0 ? current_[static_cast<std::size_t>(k)]
                : 0.05 * applied_stiffness(i) + 0.02 * std::abs(v_[i]);
}

double Plant::gravity_torque_nm(std::size_t i) const noexcept {
  const int k = arm_slot(i);
  return k >= 0 ? gravity_[static_cast<std::size_t>(k)] : 0.0;
}

std::array<double, 3> Plant::tool_point_m() const noexcept {
  std::array<double, kArmJoints> q{};
  for (std::size_t k = 0; k < kArmJoints; ++k) q[k] = q_[arm_index()[k]];
  const Kinematics kin(q, o_.arm);
  return {kin.tool.x(), kin.tool.y(), kin.tool.z()};
}

float Plant::applied_stiffness(std::size_t i) const noexcept {
  static constexpr std::array<float, 4> kFactor = {1.0f, 1.0f, 0.7f, 0.0f};
  const float s = std::clamp(active_.stiffness[i], 0.0f, 1.0f);
  float f = kFactor[std::min<std::size_t>(status[i], 3)];
  if (const int k = arm_slot(i); k >= 0) {
    f = std::min(f, static_cast<float>(heat_factor(static_cast<std::size_t>(k))));
  }
  return s * f;
}

float Plant::measured(std::size_t i) const noexcept {
  constexpr double lsb = 2 * std::numbers::pi / 4096;
  return static_cast<float>(std::round(q_[i] / lsb) * lsb);
}

void Plant::step_arm(double dt_s, const std::array<double, kArmJoints>& target,
                     const std::array<double, kArmJoints>& target_rate) noexcept {
  const ArmModel& a = o_.arm;
  const auto& arm = arm_index();
  const Vector3d g(0, 0, -a.gravity_m_s2);
  const int n = std::max(1, static_cast<int>(std::ceil(dt_s / 0.0005)));
  const double h = dt_s / n;
  std::array<double, kArmJoints> q{}, v{}, current_sq{};
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    q[k] = q_[arm[k]];
    v[k] = v_[arm[k]];
  }
  double force_sum = 0;
  for (int step = 0; step < n; ++step) {
    const Kinematics kin(q, a);
    // The pen tip's velocity, and the table's push on it.
    Vector3d tip_v = Vector3d::Zero();
    for (std::size_t k = 0; k < kArmJoints; ++k) {
      tip_v += v[k] * kin.axis[k].cross(kin.tool - kin.origin[k]);
    }
    Vector3d f = Vector3d::Zero();
    const Table& t = o_.table;
    if (t.present && kin.tool.x() >= t.edge_x_m && kin.tool.z() < t.z_m) {
      if (!in_contact_) {
        max_strike_ = std::max(max_strike_, -tip_v.z());
        ++contacts_;
      }
      in_contact_ = true;
      const double normal =
          std::max(0.0, t.stiffness_n_m * (t.z_m - kin.tool.z()) - t.damping_ns_m * tip_v.z());
      f.z() = normal;
      // Friction on the paper against the tip's sliding, smoothed near rest.
      const Vector3d slide(tip_v.x(), tip_v.y(), 0.0);
      const double speed = slide.norm();
      if (speed > 1e-9) f -= t.friction * normal * std::min(1.0, speed / 1e-3) * slide / speed;
    } else {
      in_contact_ = false;
    }
    force_sum += f.z();
    for (std::size_t j = 0; j < kArmJoints; ++j) {
      // Gravity on everything outboard of the joint, and the pen.
      Vector3d m = Vector3d::Zero();
      double inertia = a.rotor_kgm2[j];
      for (std::size_t k = j; k < kArmJoints; ++k) {
        const Vector3d r = kin.com[k] - kin.origin[j];
        m += r.cross(kLinks[k].mass_kg * g);
        inertia += kLinks[k].mass_kg * kin.axis[j].cross(r).squaredNorm();
      }
      const Vector3d rt = kin.tool - kin.origin[j];
      m += rt.cross(a.pen_mass_kg * g + f);
      inertia += a.pen_mass_kg * kin.axis[j].cross(rt).squaredNorm();
      const double external = kin.axis[j].dot(m);
      if (step == 0) gravity_[j] = kin.axis[j].dot(m - rt.cross(f));
      // The servo: PD on the error, limited to stiffness × stall × heat, less with speed.
      const double s = applied_stiffness(arm[j]);  // commanded × the temperature's factor
      double limit = s * a.stall_nm[j];
      double tau = a.kp_nm_rad[j] * (target[j] - q[j]) + a.kd_nms_rad[j] * (target_rate[j] - v[j]);
      if (sign(tau) == sign(v[j])) {
        limit *= std::max(0.0, 1.0 - std::abs(v[j]) / o_.max_speed_rad_s[arm[j]]);
      }
      tau = std::clamp(tau, -limit, limit);
      const double i_a =
          std::abs(tau) / a.stall_nm[j] * a.stall_current_a[j] + a.holding_current_a * s;
      current_sq[j] += i_a * i_a;
      // Gear friction: stiction holds the joint while the drive is within it.
      const double drive = tau + external - a.viscous_nms[j] * v[j];
      double vn;
      if (std::abs(v[j]) < 1e-4 && std::abs(drive) <= a.coulomb_nm[j]) {
        vn = 0.0;
      } else {
        const double fric = a.coulomb_nm[j] * (v[j] != 0 ? sign(v[j]) : sign(drive));
        vn = v[j] + (drive - fric) / inertia * h;
        if (v[j] != 0 && sign(vn) != sign(v[j]) && std::abs(drive) <= a.coulomb_nm[j]) vn = 0.0;
      }
      v[j] = vn;
    }
    for (std::size_t k = 0; k < kArmJoints; ++k) {
      q[k] += v[k] * h;
      const std::size_t i = arm[k];
      if (q[k] < o_.min_rad[i]) {
        q[k] = o_.min_rad[i];
        v[k] = std::max(0.0, v[k]);
      } else if (q[k] > o_.max_rad[i]) {
        q[k] = o_.max_rad[i];
        v[k] = std::min(0.0, v[k]);
      }
    }
  }
  contact_n_ = force_sum / n;
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    q_[arm[k]] = q[k];
    v_[arm[k]] = v[k];
    current_[k] = std::sqrt(current_sq[k] / n) + 0.02;  // plus the board's idle draw
    // Copper loss heats the motor; it cools toward ambient.
    const double p = a.winding_ohm * current_sq[k] / n;
    const double ss = a.ambient_c + p * a.thermal_resistance_k_w;
    temp_c_[k] += (ss - temp_c_[k]) * (1.0 - std::exp(-dt_s / a.thermal_time_constant_s));
  }
}

void Plant::step(double dt_s) noexcept {
  step_physics(dt_s);
  if (!guided_) return;
  // The hand: guided joints are where the script puts them.
  t_s_ += dt_s;
  std::normal_distribution<double> noise(0.0, o_.guide_noise_rad > 0 ? o_.guide_noise_rad : 1.0);
  for (std::size_t i = 0; i < kJointCount; ++i) {
    const core::GuideTrack& g = o_.guide[i];
    if (g.empty()) continue;
    const double q = g.at(t_s_);
    v_[i] = dt_s > 0 ? (q - g.at(t_s_ - dt_s)) / dt_s : 0.0;
    q_[i] =
        std::clamp(q + (o_.guide_noise_rad > 0 ? noise(rng_) : 0.0), o_.min_rad[i], o_.max_rad[i]);
  }
}

void Plant::step_physics(double dt_s) noexcept {
  // The delay line: this tick's newest command goes in, the one delay_ticks old acts.
  ring_[head_] = pending_;
  active_ = ring_[(head_ + ring_.size() - static_cast<std::size_t>(o_.delay_ticks)) % ring_.size()];
  head_ = (head_ + 1) % ring_.size();
  const auto& arm = arm_index();
  for (std::size_t i = 0; i < kJointCount; ++i) {
    if (arm_slot(i) >= 0) continue;  // the arm: step_arm()
    const double s = applied_stiffness(i);
    const double target =
        std::clamp(static_cast<double>(active_.position[i]), o_.min_rad[i], o_.max_rad[i]);
    double v = s * (target - q_[i]) / o_.time_constant_s;
    const double vmax = o_.max_speed_rad_s[i];
    v = std::clamp(v, -vmax, vmax);
    // Do not overshoot the target within the tick.
    double dq = v * dt_s;
    if (std::abs(dq) > std::abs(target - q_[i])) dq = target - q_[i];
    q_[i] = std::clamp(q_[i] + dq, o_.min_rad[i], o_.max_rad[i]);
    v_[i] = dt_s > 0 ? dq / dt_s : 0.0;
  }
  if (!o_.arm.enabled || !(dt_s > 0)) return;
  std::array<double, kArmJoints> target{}, rate{};
  for (std::size_t k = 0; k < kArmJoints; ++k) {
    const std::size_t i = arm[k];
    target[k] = std::clamp(static_cast<double>(active_.position[i]), o_.min_rad[i], o_.max_rad[i]);
    rate[k] = have_prev_target_ ? (target[k] - prev_target_[k]) / dt_s : 0.0;
  }
  prev_target_ = target;
  have_prev_target_ = true;
  step_arm(dt_s, target, rate);
}

}  // namespace sketchbot::hal::nao::sim
