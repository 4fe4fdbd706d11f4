#include "sketchbot/hal/canopen/sim/drive_sim.hpp"

#include "drive_sim_detail.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace sketchbot::hal::canopen::sim {
const char* to_string(FaultKind k) noexcept {
  switch (k) {
    case FaultKind::emcy:
      return "emcy";
    case FaultKind::blocked:
      return "blocked";
    case FaultKind::silent:
      return "silent";
    case FaultKind::no_sdo_reply:
      return "no-sdo-reply";
    case FaultKind::late_boot:
      return "late-boot";
    case FaultKind::boot_in_fault:
      return "boot-in-fault";
    case FaultKind::fault_persists:
      return "fault-persists";
  }
  return "?";
}

DriveSimulator::DriveSimulator(std::vector<DriveSpec> drives, double substep_s, const Clock& clock)
    : substep_s_(substep_s), clock_(clock) {
  drives_.resize(drives.size());  // never resized again: the dictionaries point into it
  for (std::size_t i = 0; i < drives.size(); ++i) {
    Drive& d = drives_[i];
    d.spec = std::move(drives[i]);
    d.model = mit::sim::ActuatorModel(d.spec.plant, d.spec.initial_rad);
    build_dictionary(d);
  }
  faults_.reserve(32);
}

std::vector<can::Filter> DriveSimulator::filters() const {
  std::vector<can::Filter> f;
  f.push_back(can::exact_standard_id(kNmtId));
  f.push_back(can::exact_standard_id(kSyncId));
  f.push_back({0x700, 0x780 | CAN_EFF_FLAG | CAN_RTR_FLAG});  // heartbeats (the host's)
  for (const Drive& d : drives_) {
    f.push_back(can::exact_standard_id(sdo_request_id(d.spec.node)));
    for (int k = 1; k <= 4; ++k) f.push_back(can::exact_standard_id(rpdo_id(k, d.spec.node)));
  }
  return f;
}

void DriveSimulator::inject(const Fault& f) {
  faults_.push_back(f);
}

bool DriveSimulator::active(FaultKind k, std::size_t drive) const noexcept {
  for (const Fault& f : faults_) {
    if (f.kind != k || f.drive != static_cast<int>(drive)) continue;
    if (f.active.contains(static_cast<std::int64_t>(drives_[drive].record.frames))) return true;
  }
  return false;
}

std::uint16_t DriveSimulator::code_of(FaultKind k, std::size_t drive) const noexcept {
  for (const Fault& f : faults_) {
    if (f.kind == k && f.drive == static_cast<int>(drive)) return f.code;
  }
  return 0;
}

void DriveSimulator::send(const Frame& f) noexcept {
  if (out_ == nullptr || out_->send(f) != can::TxStatus::ok) ++send_failures_;
}

void DriveSimulator::power_on() noexcept {
  const std::int64_t now = clock_.now_ns();
  advance_to(now);
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    std::int64_t delay = 0;
    for (const Fault& f : faults_) {
      if (f.kind == FaultKind::late_boot && f.drive == static_cast<int>(i)) delay = f.delay_ns;
    }
    d.booted = false;
    d.boot_at_ns = now + delay;
    d.state = DriveState::not_ready_to_switch_on;
  }
  timers(now);
}

void DriveSimulator::reset_communication(Drive& d, bool node) noexcept {
  for (std::size_t i = 0; i < d.entries; ++i) {
    Entry& e = d.od[i];
    const bool comm = e.index < 0x2000;
    if (comm || node) e.value = e.initial;
  }
  for (Pdo& p : d.rpdo) p = Pdo{p.cob, p.type, p.count, p.map};
  for (Pdo& p : d.tpdo) p = Pdo{p.cob, p.type, p.count, p.map};
  d.host_seen_ns = -1;
  d.velocity_offset_mapped = false;
  d.velocity_offset = d.torque_offset_nm = 0;
  d.heartbeat_lost = false;
  d.sdo_upload = d.sdo_download = false;
  d.nmt = NmtState::boot_up;
  d.booted = false;
  d.boot_at_ns = clock_.now_ns();
  for (const Fault& f : faults_) {
    if (f.kind == FaultKind::late_boot && &drives_[static_cast<std::size_t>(f.drive)] == &d) {
      d.boot_at_ns += f.delay_ns;
    }
  }
  if (node) {
    d.state = DriveState::not_ready_to_switch_on;
  }
}

void DriveSimulator::advance_to(std::int64_t t_ns) noexcept {
  if (!started_) {
    t_ns_ = t_ns;
    started_ = true;
    return;
  }
  if (t_ns <= t_ns_) return;
  const double dt = static_cast<double>(t_ns - t_ns_) * 1e-9;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    if (!d.blocked && active(FaultKind::blocked, i)) {
      d.blocked = true;
      d.blocked_at_rad = d.model.position_rad();
    }
    if (d.blocked) {
      d.model = mit::sim::ActuatorModel(d.spec.plant, d.blocked_at_rad);
    } else {
      d.model.step(law(d), dt, substep_s_);
    }
  }
  t_ns_ = t_ns;
}

mit::sim::MitLaw DriveSimulator::law(const Drive& d) const noexcept {
  mit::sim::MitLaw l;
  switch (d.state) {
    case DriveState::operation_enabled: {
      const Entry* mode = find(d, 0x6060, 0);
      if (mode != nullptr && as_i8(mode->value) == 10) {
        l.t_ff = d.target_torque_nm + d.torque_offset_nm;
      } else if (d.have_target) {
        l.p_des = d.target_rad;
        l.v_des = d.velocity_offset_mapped ? d.velocity_offset : d.target_velocity;
        l.t_ff = d.torque_offset_nm;
        l.kp = d.spec.servo_kp;
        l.kd = d.spec.servo_kd;
      } else {
        l.p_des = d.model.position_rad();
        l.kp = d.spec.servo_kp;
        l.kd = d.spec.servo_kd;
      }
      break;
    }
    case DriveState::quick_stop_active:
    case DriveState::fault_reaction_active:
      l.kd = d.spec.quick_stop_kd;  // brake to a standstill
      break;
    default:
      break;  // no torque: the power stage is off
  }
  return l;
}

void DriveSimulator::handle(std::size_t i, const Frame& f, std::int64_t now) noexcept {
  Drive& d = drives_[i];
  const std::uint32_t id = can::frame_id(f);
  const std::uint8_t n = d.spec.node;
  if (id == kNmtId) {
    if (f.len != 2 || (f.data[1] != 0 && f.data[1] != n)) return;
    if (!d.booted) return;  // still booting: nothing is heard yet
    switch (static_cast<NmtCommand>(f.data[0])) {
      case NmtCommand::start:
        d.nmt = NmtState::operational;
        break;
      case NmtCommand::stop:
        d.nmt = NmtState::stopped;
        break;
      case NmtCommand::enter_pre_operational:
        d.nmt = NmtState::pre_operational;
        break;
      case NmtCommand::reset_node:
        reset_communication(d, true);
        break;
      case NmtCommand::reset_communication:
        reset_communication(d, false);
        break;
    }
    return;
  }
  if (!d.booted) return;
  if (id == kSyncId) {
    on_sync(d, now);
    return;
  }
  if (id > 0x700 && id <= 0x77F) {
    Heartbeat hb;
    const std::uint32_t consumer = value(d, 0x1016, 1);
    const std::uint8_t watched = static_cast<std::uint8_t>(consumer >> 16);
    if (decode_heartbeat(f, hb) && consumer != 0 && hb.node == watched) {
      d.host_seen_ns = now;
      d.heartbeat_lost = false;
      ++d.record.host_heartbeats;
      d.record.last_host_heartbeat_ns = now;
    }
    return;
  }
  if (id == sdo_request_id(n)) {
    if (d.nmt == NmtState::stopped || active(FaultKind::no_sdo_reply, i)) return;
    handle_sdo(d, f);
    return;
  }
  for (Pdo& p : d.rpdo) {
    if ((p.cob->value & kPdoInvalid) != 0 || (p.cob->value & CAN_SFF_MASK) != id) continue;
    if (d.nmt != NmtState::operational) return;
    for (std::uint8_t b = 0; b < f.len && b < 8; ++b) p.data[b] = f.data[b];
    p.len = f.len;
    p.pending = true;
    if (p.type->value >= 254) apply_rpdo(d, p);
    return;
  }
}

void DriveSimulator::timers(std::int64_t now) noexcept {
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    Drive& d = drives_[i];
    const bool silent = active(FaultKind::silent, i);
    if (!d.booted) {
      if (now < d.boot_at_ns) continue;
      d.booted = true;
      d.nmt = NmtState::pre_operational;
      if (d.state == DriveState::not_ready_to_switch_on) {
        const bool persists = active(FaultKind::fault_persists, i);
        const bool in_fault = persists || active(FaultKind::boot_in_fault, i);
        d.state = in_fault ? DriveState::fault : DriveState::switch_on_disabled;
        const std::uint16_t code =
            code_of(persists ? FaultKind::fault_persists : FaultKind::boot_in_fault, i);
        if (in_fault && code != 0) {
          if (Entry* c = find(d, 0x603F, 0)) c->value = code;
          if (Entry* r = find(d, 0x1001, 0)) r->value = 0x01;
        }
      }
      if (!silent) send(heartbeat_frame(d.spec.node, NmtState::boot_up));
      d.next_heartbeat_ns = now;
    }
    // EMCY faults injected at a frame count.
    for (const Fault& f : faults_) {
      if (f.kind == FaultKind::emcy && f.drive == static_cast<int>(i) &&
          f.active.contains(static_cast<std::int64_t>(d.record.frames)) &&
          d.record.last_emcy != f.code && d.state != DriveState::fault &&
          d.state != DriveState::fault_reaction_active) {
        raise(d, f.code);
        enter(d,
              d.state == DriveState::operation_enabled ? DriveState::fault_reaction_active
                                                       : DriveState::fault,
              now, "EMCY");
      }
    }
    // Heartbeat producer.
    const std::uint32_t producer_ms = value(d, 0x1017, 0);
    if (producer_ms > 0 && now >= d.next_heartbeat_ns) {
      if (!silent) {
        send(heartbeat_frame(d.spec.node, d.nmt));
        ++d.record.heartbeats_sent;
      }
      d.next_heartbeat_ns = now + static_cast<std::int64_t>(producer_ms) * 1'000'000;
    }
    // Heartbeat consumer: the drive guards itself when the host falls silent.
    const std::uint32_t consumer = value(d, 0x1016, 1);
    const std::int64_t limit_ns = static_cast<std::int64_t>(consumer & 0xFFFF) * 1'000'000;
    if (consumer != 0 && limit_ns > 0 && d.host_seen_ns >= 0 && !d.heartbeat_lost &&
        now - d.host_seen_ns > limit_ns) {
      d.heartbeat_lost = true;
      ++d.record.heartbeat_losses;
      raise(d, 0x8130);
      switch (as_i16(value(d, 0x6007, 0))) {
        case 1:
          enter(d,
                d.state == DriveState::operation_enabled ? DriveState::fault_reaction_active
                                                         : DriveState::fault,
                now, "heartbeat loss");
          break;
        case 2:
          enter(d, DriveState::switch_on_disabled, now, "heartbeat loss");
          break;
        case 3:
          if (d.state == DriveState::operation_enabled) {
            enter(d, DriveState::quick_stop_active, now, "heartbeat loss");
          }
          break;
        default:
          break;
      }
    }
    // Stops: brake for stop_time_s, then the power goes off.
    const std::int64_t stop_ns = static_cast<std::int64_t>(d.spec.stop_time_s * 1e9);
    if (d.state == DriveState::fault_reaction_active && now - d.stop_started_ns >= stop_ns) {
      enter(d, DriveState::fault, now, "fault reaction done");
    }
    if (d.state == DriveState::quick_stop_active && now - d.stop_started_ns >= stop_ns) {
      const std::int16_t option = as_i16(value(d, 0x605A, 0));
      if (option >= 0 && option <= 4)
        enter(d, DriveState::switch_on_disabled, now, "quick stop done");
    }
  }
}

void DriveSimulator::on_frame(const can::RxFrame& rx) noexcept {
  const std::int64_t now = clock_.now_ns();
  // The frame counts from when it reached the bus (its receive stamp), not from when this
  // process got to it: a simulator scheduled late must not take the host for silent.
  const std::int64_t at = rx.stamp_ns > 0 && rx.stamp_ns <= now ? rx.stamp_ns : now;
  advance_to(now);
  timers(at);
  const Frame& f = rx.frame;
  if (can::is_error(f) || can::is_extended(f) || can::is_remote(f)) return;
  for (std::size_t i = 0; i < drives_.size(); ++i) {
    ++drives_[i].record.frames;
    if (active(FaultKind::silent, i)) continue;
    handle(i, f, at);
  }
  timers(now);
}

void DriveSimulator::poll() noexcept {
  const std::int64_t now = clock_.now_ns();
  advance_to(now);
  timers(now);
}

}  // namespace sketchbot::hal::canopen::sim
