#include "identify/identify_rig.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <numbers>

#include "sketchbot/hal/nao/arm.hpp"
#include "sketchbot/hal/nao/arm_gravity.hpp"
#include "sketchbot/kinematics/fk.hpp"

namespace sketchbot::tools::identify {

namespace {
std::atomic<bool> g_stop{false};
}  // namespace

bool Rig::stop_requested() {
  return g_stop.load();
}
void Rig::request_stop() {
  g_stop.store(true);
}

Rig::Rig(const config::RobotConfig& cfg, const motion::PathGeometry& g, BringUp& up,
         double min_height_m)
    : cfg_(cfg),
      g_(g),
      up_(up),
      min_height_m_(min_height_m),
      effort_(up.backend().command_interface() == hal::CommandInterface::effort),
      period_(cfg.loop.period_s) {
  for (const config::JointConfig& j : cfg.joints) models_.push_back(j.model);
}

Eigen::Vector3d Rig::tip_table(const Joints& q) const {
  const kinematics::JointLayout layout = cfg_.layout();
  kinematics::DrivenJoints d;
  for (int k = 0; k < 3; ++k)
    d[k] = q[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
  const Eigen::Vector3d robot = kinematics::fk(g_.arm, d);
  return g_.table_to_robot.a.inverse() * (robot - g_.table_to_robot.t);
}

double Rig::height_m(const Joints& q) const {
  return tip_table(q).z() - g_.drawing_height_m;
}

std::string Rig::first_read() {
  if (up_.backend().read(state_) == hal::Status::fault)
    return "the backend faulted: " + up_.backend().report().fault;
  for (std::size_t i = 0; i < cfg_.joints.size(); ++i) {
    if (!std::isfinite(state_.position_rad[i]))
      return "the first measurement of " + cfg_.joints[i].name + " is not a number";
    last_ref_[i] = state_.position_rad[i];
  }
  next_ns_ = up_.clock().now_ns();
  return "";
}

std::string Rig::run(const Reference& ref, double duration_s, Record* rec, bool watch,
                     bool stoppable) {
  hal::Backend& backend = up_.backend();
  const auto period_ns = static_cast<std::int64_t>(period_ * 1e9 + 0.5);
  const auto cycles = static_cast<long>(std::ceil(duration_s / period_ - 1e-9));
  RefPoint r;
  for (long k = 0; k < cycles; ++k) {
    next_ns_ += period_ns;
    if (backend.pacing() != hal::Pacing::hardware) up_.clock().sleep_until_ns(next_ns_);
    if (backend.read(state_) == hal::Status::fault)
      return "the backend faulted: " + backend.report().fault;
    if (stoppable && g_stop.load()) return "stopped by a signal";
    Joints measured{};
    for (std::size_t i = 0; i < cfg_.joints.size(); ++i) measured[i] = state_.position_rad[i];
    if (watch && height_m(measured) < min_height_m_) {
      return "the pen tip came within " + std::to_string(std::lround(min_height_m_ * 1e3)) +
             " mm of the paper (at " + std::to_string(height_m(measured) * 1e3) +
             " mm; the reference at " + std::to_string(height_m(last_ref_) * 1e3) + " mm)";
    }
    const double t = static_cast<double>(k) * period_;
    ref(t, r);
    hal::JointCommand cmd{};
    for (std::size_t i = 0; i < cfg_.joints.size(); ++i) {
      const config::JointConfig& j = cfg_.joints[i];
      cmd.position_rad[i] = std::clamp(r.q[i], j.min_rad, j.max_rad);
      if (effort_) {
        cmd.velocity_rad_s[i] = r.qd[i];
        cmd.kp[i] = j.impedance_kp;
        cmd.kd[i] = j.impedance_kd;
        // The weight as the models know it holds the arm; the record's torque is measured.
        const config::JointConfig::Model& m = models_[i];
        cmd.effort_nm[i] = r.tau[i] + m.gravity_nm * std::sin(r.q[i] - m.gravity_zero_rad);
      } else {
        cmd.stiffness[i] = j.stiffness;  // velocity 0: the backend adds no lead of its own
      }
    }
    if (compensate_) compensate(r, cmd);
    (void)backend.write(cmd);
    last_ref_ = r.q;
    if (rec) {
      Joints tau{};
      for (std::size_t i = 0; i < cfg_.joints.size(); ++i) tau[i] = state_.effort_nm[i];
      rec->t.push_back(t);
      rec->q.push_back(measured);
      rec->tau.push_back(tau);
      rec->u.push_back(cmd.position_rad);
    }
  }
  return "";
}

void Rig::compensate(const RefPoint& r, hal::JointCommand& cmd) const {
  const kinematics::JointLayout layout = cfg_.layout();
  std::array<double, hal::nao::kArmChain> q{};
  for (std::size_t c = 0; c < q.size(); ++c) {
    const int i = layout.chain[c];
    q[c] = i >= 0 ? r.q[static_cast<std::size_t>(i)] : 0.0;
  }
  const auto tau = hal::nao::right_arm_gravity_nm(q, comp_.pen_kg, comp_.tool_m);
  constexpr double blend = hal::nao::NaoArmOptions::kFrictionBlendRadS;
  for (std::size_t c = 0; c < q.size(); ++c) {
    const int i = layout.chain[c];
    if (i < 0 || !(comp_.gain_nm_rad[c] > 0)) continue;
    const auto u = static_cast<std::size_t>(i);
    const double ahead = comp_.friction_nm[c] * std::clamp(r.qd[u] / blend, -1.0, 1.0);
    cmd.position_rad[u] += (ahead - tau[c]) / comp_.gain_nm_rad[c];
  }
}

std::string Rig::move_to(const Joints& to, bool stoppable) {
  const Joints from = last_ref_;
  double T = 0.5;
  for (std::size_t i = 0; i < cfg_.joints.size(); ++i) {
    const double vmax = cfg_.joints[i].max_speed_rad_s * cfg_.motion.approach_speed_fraction;
    T = std::max(T, std::numbers::pi / 2 * std::abs(to[i] - from[i]) / vmax);
  }
  const std::size_t n = cfg_.joints.size();
  return run(
      [&](double t, RefPoint& r) {
        const double x = std::clamp(t / T, 0.0, 1.0);
        const double s = 0.5 - 0.5 * std::cos(std::numbers::pi * x);
        const double ds = x < 1 ? 0.5 * std::numbers::pi * std::sin(std::numbers::pi * x) / T : 0;
        for (std::size_t i = 0; i < n; ++i) {
          r.q[i] = from[i] + (to[i] - from[i]) * s;
          r.qd[i] = (to[i] - from[i]) * ds;
          r.tau[i] = 0;
        }
      },
      T + 0.3, nullptr, false, stoppable);
}

}  // namespace sketchbot::tools::identify
