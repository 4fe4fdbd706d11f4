#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

#include <limits>

namespace sketchbot::hal::mit::sim {

using can::Frame;

const char* to_string(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::silent:
      return "silent";
    case FaultKind::stuck_encoder:
      return "stuck";
    case FaultKind::garbage:
      return "garbage";
    case FaultKind::nan:
      return "nan";
    case FaultKind::late:
      return "late";
    case FaultKind::wrong_id:
      return "wrong-id";
    case FaultKind::bus_off:
      return "bus-off";
    case FaultKind::encoder_offset:
      return "encoder-offset";
  }
  return "?";
}

ActuatorSimulator::ActuatorSimulator(std::vector<SimJoint> joints, double substep_s,
                                     const Clock& clock)
    : substep_s_(substep_s), clock_(clock) {
  joints_.reserve(joints.size());
  for (SimJoint& j : joints) {
    Joint s;
    s.model = ActuatorModel(j.params, j.initial_position_rad);
    s.cfg = std::move(j);
    joints_.push_back(std::move(s));
  }
  faults_.reserve(32);
}

std::vector<can::Filter> ActuatorSimulator::command_filters() const {
  std::vector<can::Filter> f;
  for (const Joint& j : joints_) f.push_back(can::exact_standard_id(j.cfg.can_id));
  return f;
}

void ActuatorSimulator::inject(const Fault& f) {
  faults_.push_back(f);
}

bool ActuatorSimulator::active(FaultKind k, int joint, std::uint64_t frames,
                               const Fault** which) const noexcept {
  for (const Fault& f : faults_) {
    if (f.kind != k) continue;
    const bool bus_wide = k == FaultKind::bus_off;
    if (!bus_wide && f.joint != joint) continue;
    if (f.active.contains(static_cast<std::int64_t>(frames))) {
      if (which != nullptr) *which = &f;
      return true;
    }
  }
  return false;
}

void ActuatorSimulator::advance_to(std::int64_t t_ns) noexcept {
  if (!started_) {
    t_ns_ = start_ns_ = t_ns;
    started_ = true;
    return;
  }
  if (t_ns <= t_ns_) return;
  const double dt = static_cast<double>(t_ns - t_ns_) * 1e-9;
  const double t = static_cast<double>(t_ns - start_ns_) * 1e-9;
  for (Joint& j : joints_) {
    static const MitLaw kLimp{};
    j.model.step(j.enabled ? j.law : kLimp, dt, substep_s_);
    if (!j.cfg.guide.empty()) {  // the hand is stronger than the motor
      const double q = j.cfg.guide.at(t);
      const double v = (q - j.cfg.guide.at(t - dt)) / dt;
      double e = 0;
      if (j.cfg.guide_noise_rad > 0) {  // a normal distribution needs a spread above 0
        std::normal_distribution<double> noise(0.0, j.cfg.guide_noise_rad);
        e = noise(noise_rng_);
      }
      j.model.put(q + e, v);
    }
  }
  t_ns_ = t_ns;
}

void ActuatorSimulator::send(const Frame& f) noexcept {
  if (out_ == nullptr || out_->send(f) != can::TxStatus::ok) {
    ++counters_.send_failures;
    return;
  }
  ++counters_.replies;
}

void ActuatorSimulator::flush_delayed(std::int64_t now) noexcept {
  for (Joint& j : joints_) {
    std::size_t kept = 0;
    for (std::size_t i = 0; i < j.delayed_count; ++i) {
      if (j.delayed[i].due_ns <= now) {
        send(j.delayed[i].frame);
      } else {
        j.delayed[kept++] = j.delayed[i];
      }
    }
    j.delayed_count = kept;
  }
}

void ActuatorSimulator::poll() noexcept {
  const std::int64_t now = clock_.now_ns();
  advance_to(now);
  flush_delayed(now);
  check_restart(now);
}

void ActuatorSimulator::check_restart(std::int64_t now) noexcept {
  if (bus_off_sent_ && !restart_sent_) {
    const Fault* f = nullptr;
    if (active(FaultKind::bus_off, -1, counters_.frames, &f) && f->delay_ns > 0 &&
        now - bus_off_at_ns_ >= f->delay_ns) {
      Frame e{};
      e.can_id = CAN_ERR_FLAG | CAN_ERR_RESTARTED;
      e.len = CAN_ERR_DLC;
      restart_sent_ = true;
      send(e);
    }
  }
}

void ActuatorSimulator::reply(Joint& j, std::size_t index, std::int64_t now) noexcept {
  const int ji = static_cast<int>(index);
  Frame f{};
  if (active(FaultKind::garbage, ji, j.frames)) {
    f = can::make_frame(j.cfg.reply_id, {0xAA, 0x55, 0xAA});
  } else {
    mit::MitReply r;
    r.motor_id = static_cast<std::uint8_t>(j.cfg.can_id & 0xFF);
    if (active(FaultKind::wrong_id, ji, j.frames)) r.motor_id ^= 0x80;
    if (active(FaultKind::stuck_encoder, ji, j.frames)) {
      if (!j.stuck) {
        j.stuck = true;
        j.stuck_at_rad = j.model.measured_position_rad() - j.zero_offset_rad;
      }
      r.position_rad = j.stuck_at_rad;
      r.velocity_rad_s = 0;
    } else {
      r.position_rad = j.model.measured_position_rad() - j.zero_offset_rad;
      r.velocity_rad_s = j.model.velocity_rad_s();
    }
    const Fault* shifted = nullptr;
    if (active(FaultKind::encoder_offset, ji, j.frames, &shifted))
      r.position_rad += shifted->offset_rad;
    r.torque_nm = j.enabled ? j.model.motor_torque_nm(j.law) : 0.0;
    if (active(FaultKind::nan, ji, j.frames)) {
      r.position_rad = r.velocity_rad_s = r.torque_nm = std::numeric_limits<double>::quiet_NaN();
    }
    r.temperature_c = 30;
    r.rotor_temperature_c = 32;
    r.status = j.enabled ? 1 : 0;
    r.voltage_v = 24;
    mit::encode_reply(j.cfg.reply_id, r, j.cfg.ranges, j.cfg.variant, f);
  }
  const Fault* late = nullptr;
  if (active(FaultKind::late, ji, j.frames, &late) && late->delay_ns > 0) {
    if (j.delayed_count == j.delayed.size()) {
      for (std::size_t i = 1; i < j.delayed.size(); ++i) j.delayed[i - 1] = j.delayed[i];
      --j.delayed_count;
    }
    j.delayed[j.delayed_count++] = Delayed{now + late->delay_ns, f};
    return;
  }
  send(f);
}

void ActuatorSimulator::on_frame(const can::RxFrame& rx) noexcept {
  const std::int64_t now = clock_.now_ns();
  advance_to(now);
  flush_delayed(now);
  check_restart(now);
  ++counters_.frames;
  const Frame& f = rx.frame;
  if (can::is_error(f)) return;
  // A bus-off controller neither sends nor receives.
  if (active(FaultKind::bus_off, -1, counters_.frames)) {
    if (!bus_off_sent_) {
      Frame e{};
      e.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
      e.len = CAN_ERR_DLC;
      bus_off_sent_ = true;
      bus_off_at_ns_ = now;
      send(e);
    }
    if (!restart_sent_) return;
  }
  Joint* j = nullptr;
  std::size_t index = 0;
  if (!can::is_extended(f) && !can::is_remote(f)) {
    for (std::size_t i = 0; i < joints_.size(); ++i) {
      if (joints_[i].cfg.can_id == can::frame_id(f)) {
        j = &joints_[i];
        index = i;
        break;
      }
    }
  }
  if (j == nullptr) {
    ++counters_.ignored;
    return;
  }
  ++j->frames;
  if (active(FaultKind::silent, static_cast<int>(index), j->frames)) return;
  mit::MitSpecial special{};
  if (mit::classify_special(f, special)) {
    ++counters_.specials;
    switch (special) {
      case mit::MitSpecial::enter_motor_mode:
        j->enabled = true;
        j->law = MitLaw{};
        break;
      case mit::MitSpecial::exit_motor_mode:
        j->enabled = false;
        j->law = MitLaw{};
        break;
      case mit::MitSpecial::set_zero:
        if (!j->enabled) j->zero_offset_rad = j->model.measured_position_rad();
        break;
      case mit::MitSpecial::clear_error:
        break;
    }
    reply(*j, index, now);
    return;
  }
  mit::MitCommand c{};
  if (!mit::decode_command(f, j->cfg.ranges, c)) {
    ++counters_.ignored;
    reply(*j, index, now);  // the firmware answers whatever it received
    return;
  }
  ++counters_.commands;
  // The reply carries the state before the new command acts.
  reply(*j, index, now);
  if (j->enabled) {
    j->law = MitLaw{c.position_rad + j->zero_offset_rad, c.velocity_rad_s, c.kp, c.kd, c.torque_nm};
  }
}

}  // namespace sketchbot::hal::mit::sim
