#include "sketchbot/hal/nao/arm.hpp"

#include <algorithm>
#include <cmath>

namespace sketchbot::hal::nao {

Result<> NaoArm::configure() {
  const std::size_t n = opt_.joint_names.size();
  if (n == 0 || n > kMaxJoints) {
    return fail("nao: expected 1 to " + std::to_string(kMaxJoints) + " joints, got " +
                std::to_string(n));
  }
  driven_ = {};
  for (std::size_t i = 0; i < n; ++i) {
    const int k = joint_index(opt_.joint_names[i]);
    if (k < 0) return fail("nao: '" + opt_.joint_names[i] + "' is not a NAO joint");
    if (driven_[static_cast<std::size_t>(k)]) {
      return fail("nao: joint '" + opt_.joint_names[i] + "' is listed twice");
    }
    driven_[static_cast<std::size_t>(k)] = true;
    index_[i] = k;
  }
  if (!(opt_.ramp_s >= 0)) return fail("nao: the stiffness ramp time must be >= 0");
  if (!(opt_.ramp_down_s >= 0)) return fail("nao: the stiffness ramp-down time must be >= 0");
  constexpr std::array<std::string_view, kArmChain> kChain = {
      "RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"};
  for (std::size_t c = 0; c < kArmChain; ++c) chain_[c] = joint_index(kChain[c]);
  if (opt_.gravity_feedforward) {
    for (double g : opt_.servo_gain_nm_rad) {
      if (!(g > 0)) return fail("nao: gravity feedforward needs every servo gain > 0");
    }
  }
  have_previous_ = false;
  fault_joint_ = very_hot_joint_ = -1;
  very_hot_ticks_ = 0;
  return ok();
}

long NaoArm::steps(double seconds, std::int64_t cycle_ns) noexcept {
  // A whole number of ticks stays whole: 0.1 s / 10 ms is 10, not 11 where x87's extended
  // precision (the i686 build) leaves 10.000000000000000055.
  const double n = std::ceil(seconds * 1e9 / static_cast<double>(cycle_ns) - 1e-6);
  return std::max(1L, std::lround(n));
}

void NaoArm::cap_for_ramp_down(BodyCommand& c) const noexcept {
  const auto cap = static_cast<float>(std::clamp(opt_.ramp_down_from, 0.0, 1.0));
  for (float& s : c.stiffness) s = std::min(s, cap);
}

void NaoArm::capture_hold(const BodyState& body) noexcept {
  hold_ = body.position;
}

void NaoArm::measure(const BodyState& body, double dt_s, JointState& out) noexcept {
  const std::size_t n = joint_count();
  out.buttons = body.buttons;
  for (std::size_t i = 0; i < n; ++i) {
    const float q =
        static_cast<float>(body.position[static_cast<std::size_t>(index_[i])] - opt_.offset_rad[i]);
    out.position_rad[i] = q;
    out.velocity_rad_s[i] = have_previous_ && dt_s > 0 ? (q - previous_[i]) / dt_s : 0.0;
    out.effort_nm[i] = 0;  // NAO reports currents, not torques
    previous_[i] = q;
  }
  have_previous_ = true;
  // The hottest driven joint: by status, then by temperature.
  out.hottest_joint = -1;
  out.hottest_status = 0;
  out.hottest_c = 0;
  for (std::size_t i = 0; i < n; ++i) {
    const auto k = static_cast<std::size_t>(index_[i]);
    const std::uint8_t st = body.status[k];
    const double c = body.temperature[k];
    if (out.hottest_joint < 0 || st > out.hottest_status ||
        (st == out.hottest_status && c > out.hottest_c)) {
      out.hottest_joint = static_cast<std::int8_t>(i);
      out.hottest_status = st;
      out.hottest_c = c;
    }
  }
}

Status NaoArm::check_temperature(const BodyState& body) noexcept {
  Status s = Status::ok;
  bool hot = false;
  for (std::size_t i = 0; i < joint_count(); ++i) {
    const std::uint8_t t = body.status[static_cast<std::size_t>(index_[i])];
    if (t >= static_cast<std::uint8_t>(TemperatureStatus::critical)) {
      if (fault_joint_ < 0) fault_joint_ = static_cast<int>(i);
      s = Status::fault;
    } else if (t == static_cast<std::uint8_t>(TemperatureStatus::very_hot)) {
      if (very_hot_joint_ < 0) very_hot_joint_ = static_cast<int>(i);
      hot = true;
    }
  }
  if (hot) ++very_hot_ticks_;
  return s;
}

void NaoArm::others(double scale, const BodyState& body, BodyCommand& out) const noexcept {
  for (std::size_t k = 0; k < kJointCount; ++k) {
    if (driven_[k]) continue;
    const double s = opt_.other_stiffness[k];
    if (s > 0) {
      out.position[k] = hold_[k];
      out.stiffness[k] = static_cast<float>(s * scale);
    } else {
      out.position[k] = body.position[k];
      out.stiffness[k] = 0;
    }
  }
}

bool NaoArm::compose(const JointCommand& cmd, double scale, const BodyState& body,
                     BodyCommand& out) const noexcept {
  scale = std::clamp(scale, 0.0, 1.0);
  others(scale, body, out);
  bool finite = true;
  for (std::size_t i = 0; i < joint_count(); ++i) {
    finite = finite && std::isfinite(cmd.position_rad[i]) && std::isfinite(cmd.stiffness[i]);
  }
  // The targets: led by the latency, then biased against the arm's weight at the target pose.
  std::array<double, kMaxJoints> target{};
  for (std::size_t i = 0; i < joint_count(); ++i) {
    const double v = std::isfinite(cmd.velocity_rad_s[i]) ? cmd.velocity_rad_s[i] : 0.0;
    target[i] = cmd.position_rad[i] + v * opt_.command_latency_s;
  }
  if (opt_.gravity_feedforward && finite) {
    std::array<double, kArmChain> q{};
    for (std::size_t c = 0; c < kArmChain; ++c) {
      q[c] = body.position[static_cast<std::size_t>(chain_[c])];
      for (std::size_t i = 0; i < joint_count(); ++i) {
        if (index_[i] == chain_[c]) q[c] = target[i];
      }
    }
    const auto tau = right_arm_gravity_nm(q, opt_.pen_mass_kg, opt_.tool_m);
    for (std::size_t i = 0; i < joint_count(); ++i) {
      for (std::size_t c = 0; c < kArmChain; ++c) {
        if (index_[i] != chain_[c]) continue;
        const double v = std::isfinite(cmd.velocity_rad_s[i]) ? cmd.velocity_rad_s[i] : 0.0;
        const double ahead =
            opt_.friction_nm[c] * std::clamp(v / NaoArmOptions::kFrictionBlendRadS, -1.0, 1.0);
        target[i] += (ahead - tau[c]) / opt_.servo_gain_nm_rad[c];
      }
    }
  }
  for (std::size_t i = 0; i < joint_count(); ++i) {
    const auto k = static_cast<std::size_t>(index_[i]);
    if (!finite) {
      out.position[k] = body.position[k];
      out.stiffness[k] = static_cast<float>(std::clamp(opt_.ramp_down_from, 0.0, 1.0) * scale);
      continue;
    }
    out.position[k] = static_cast<float>(std::clamp(target[i], opt_.min_rad[i], opt_.max_rad[i]) +
                                         opt_.offset_rad[i]);
    out.stiffness[k] = static_cast<float>(std::clamp(cmd.stiffness[i], 0.0, 1.0) * scale);
  }
  return finite;
}

void NaoArm::compose_hold(const BodyCommand& hold, double scale, const BodyState& body,
                          BodyCommand& out) const noexcept {
  scale = std::clamp(scale, 0.0, 1.0);
  others(scale, body, out);
  for (std::size_t i = 0; i < joint_count(); ++i) {
    const auto k = static_cast<std::size_t>(index_[i]);
    out.position[k] = hold.position[k];
    out.stiffness[k] = static_cast<float>(hold.stiffness[k] * scale);
  }
}

void NaoArm::hold_here(const BodyState& body, BodyCommand& out) const noexcept {
  out.position = body.position;
  out.stiffness = {};
  for (std::size_t i = 0; i < joint_count(); ++i) {
    const auto k = static_cast<std::size_t>(index_[i]);
    out.position[k] =
        static_cast<float>(std::clamp(static_cast<double>(body.position[k]) - opt_.offset_rad[i],
                                      opt_.min_rad[i], opt_.max_rad[i]) +
                           opt_.offset_rad[i]);
    out.stiffness[k] = static_cast<float>(std::clamp(opt_.stiffness[i], 0.0, 1.0));
  }
}

void NaoArm::compose_limp(const BodyState& body, BodyCommand& out) noexcept {
  out.position = body.position;
  out.stiffness = {};
}

std::string NaoArm::temperature_line() const {
  std::string s = "temperature: ";
  if (very_hot_joint_ < 0 && fault_joint_ < 0) return s + "every driven joint below status 2";
  if (very_hot_joint_ >= 0) {
    s += opt_.joint_names[static_cast<std::size_t>(very_hot_joint_)] +
         " reached status 2 (very hot, stiffness reduced by the robot); " +
         std::to_string(very_hot_ticks_) + " ticks with a joint at status 2";
  }
  if (fault_joint_ >= 0) {
    if (very_hot_joint_ >= 0) s += "; ";
    s += opt_.joint_names[static_cast<std::size_t>(fault_joint_)] +
         " reached status 3 (critical: the robot cut its stiffness)";
  }
  return s;
}

}  // namespace sketchbot::hal::nao
