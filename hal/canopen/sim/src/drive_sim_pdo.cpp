// The simulated drive's CiA 402 state machine and its process data: the controlword, the
// RPDOs applied and the TPDOs sent at SYNC (drive_sim.hpp).
#include <algorithm>
#include <cmath>
#include <cstdlib>

#include "drive_sim_detail.hpp"

namespace sketchbot::hal::canopen::sim {

void DriveSimulator::enter(Drive& d, DriveState s, std::int64_t now, const char* why) noexcept {
  if (d.state == s) return;
  if (s == DriveState::operation_enabled) {
    d.record.enabled_at_ns = now;
    d.have_target = false;
    d.following_since_ns = -1;
    d.following_error = false;
  }
  if (d.state == DriveState::operation_enabled) {
    d.record.left_enabled_at_ns = now;
    d.record.left_to = s;
    d.record.left_because = why;
  }
  if (s == DriveState::quick_stop_active || s == DriveState::fault_reaction_active) {
    d.stop_started_ns = now;
  }
  d.state = s;
}

void DriveSimulator::raise(Drive& d, std::uint16_t code) noexcept {
  Emcy e;
  e.node = d.spec.node;
  e.code = code;
  e.error_register = (code >> 12) == 0x8 ? 0x11 : 0x01;  // generic, + communication
  if (Entry* r = find(d, 0x1001, 0)) r->value = e.error_register;
  if (Entry* c = find(d, 0x603F, 0)) c->value = code;
  if (!active(FaultKind::silent, static_cast<std::size_t>(&d - drives_.data()))) {
    send(emcy_frame(e));
    ++d.record.emcy_sent;
  }
  d.record.last_emcy = code;
}

void DriveSimulator::controlword(Drive& d, std::uint16_t cw, std::int64_t now) noexcept {
  const std::uint16_t prev = d.last_controlword;
  d.last_controlword = cw;
  const bool reset_edge = (cw & 0x80) != 0 && (prev & 0x80) == 0;
  using S = DriveState;
  if (d.state == S::fault) {
    const auto index = static_cast<std::size_t>(&d - drives_.data());
    if (reset_edge && active(FaultKind::fault_persists, index)) {
      raise(d, code_of(FaultKind::fault_persists, index));  // the cause is still there
      return;
    }
    if (reset_edge) {
      if (Entry* r = find(d, 0x1001, 0)) r->value = 0;
      if (Entry* c = find(d, 0x603F, 0)) c->value = 0;
      enter(d, S::switch_on_disabled, now, "fault reset");
    }
    return;
  }
  if ((cw & 0x80) != 0) return;  // bit 7 high outside Fault: no transition
  const bool disable_voltage = (cw & 0x02) == 0;
  const bool quick_stop = !disable_voltage && (cw & 0x04) == 0;
  const bool shutdown = (cw & 0x07) == 0x06;
  const bool switch_on = (cw & 0x0F) == 0x07;
  const bool enable = (cw & 0x0F) == 0x0F;
  switch (d.state) {
    case S::switch_on_disabled:
      if (shutdown) enter(d, S::ready_to_switch_on, now, "controlword");
      break;
    case S::ready_to_switch_on:
      if (disable_voltage || quick_stop)
        enter(d, S::switch_on_disabled, now, "controlword");
      else if (switch_on)
        enter(d, S::switched_on, now, "controlword");
      else if (enable) {  // 0x0F from ready: switch on, then enable (allowed by many drives)
        enter(d, S::switched_on, now, "controlword");
        enter(d, S::operation_enabled, now, "controlword");
      }
      break;
    case S::switched_on:
      if (disable_voltage || quick_stop)
        enter(d, S::switch_on_disabled, now, "controlword");
      else if (shutdown)
        enter(d, S::ready_to_switch_on, now, "controlword");
      else if (enable)
        enter(d, S::operation_enabled, now, "controlword");
      break;
    case S::operation_enabled:
      if (disable_voltage)
        enter(d, S::switch_on_disabled, now, "controlword");
      else if (quick_stop)
        enter(d, S::quick_stop_active, now, "quick stop");
      else if (shutdown)
        enter(d, S::ready_to_switch_on, now, "controlword");
      else if (switch_on)
        enter(d, S::switched_on, now, "controlword");
      break;
    case S::quick_stop_active:
      if (disable_voltage) enter(d, S::switch_on_disabled, now, "controlword");
      break;
    default:
      break;
  }
}

void DriveSimulator::refresh_inputs(Drive& d) noexcept {
  std::uint16_t sw = statusword_of(d.state);
  sw |= 0x0200;  // remote: the controlword is obeyed
  const double pos = d.model.measured_position_rad();
  if (d.state == DriveState::operation_enabled) {
    sw |= 0x1000;  // CSP/CST: the drive follows the command
    if (d.following_error) sw |= 0x2000;
    if (std::abs(d.target_rad - pos) * d.spec.counts_per_rad < 10) sw |= 0x0400;
  }
  if (Entry* e = find(d, 0x6041, 0)) e->value = sw;
  if (Entry* e = find(d, 0x6064, 0)) e->value = raw(saturate_i32(pos * d.spec.counts_per_rad), 4);
  if (Entry* e = find(d, 0x606C, 0)) {
    e->value = raw(saturate_i32(d.model.velocity_rad_s() * d.spec.velocity_units_per_rad_s), 4);
  }
  if (Entry* e = find(d, 0x6077, 0)) {
    const double tau = d.model.motor_torque_nm(law(d));
    const double pm = d.spec.rated_torque_nm > 0 ? tau / d.spec.rated_torque_nm * 1000.0 : 0.0;
    e->value = raw(std::llround(std::fmax(-32768.0, std::fmin(32767.0, pm))), 2);
  }
  if (Entry* e = find(d, 0x6061, 0)) e->value = value(d, 0x6060, 0);
}

bool DriveSimulator::resolve(Drive& d, Pdo& p) noexcept {
  p.resolved_count = 0;
  std::size_t bits = 0;
  const std::uint32_t n = p.count->value;
  for (std::uint32_t s = 0; s < n && s < kMaxMapped; ++s) {
    const std::uint32_t m = p.map[s]->value;
    Entry* e = find(d, static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8));
    if (e == nullptr || !e->mappable || (m & 0xFF) != e->size * 8u) return false;
    p.resolved[p.resolved_count++] = e;
    bits += m & 0xFF;
  }
  return bits <= 64;
}

void DriveSimulator::apply_rpdo(Drive& d, Pdo& p) noexcept {
  p.pending = false;
  if (!resolve(d, p)) return;
  std::size_t at = 0;
  for (std::size_t k = 0; k < p.resolved_count; ++k) {
    Entry* e = p.resolved[k];
    if (at + e->size > p.len) return;  // too short: CiA 301 says EMCY 0x8210, not applied
    e->value = get_le(&p.data[at], e->size);
    at += e->size;
    d.velocity_offset_mapped = d.velocity_offset_mapped || (e->index == 0x60B1 && e->sub == 0);
  }
  ++d.record.rpdos_applied;
  const std::int64_t now = clock_.now_ns();
  controlword(d, static_cast<std::uint16_t>(value(d, 0x6040, 0)), now);
  // The target, clamped to the software limits (0x607D), as a drive does.
  std::int64_t target = as_i32(value(d, 0x607A, 0));
  const std::int64_t lo = as_i32(value(d, 0x607D, 1)), hi = as_i32(value(d, 0x607D, 2));
  if (lo < hi) target = target < lo ? lo : (target > hi ? hi : target);
  const double rad = static_cast<double>(target) / d.spec.counts_per_rad;
  const std::uint32_t period_v = value(d, 0x60C2, 1);
  const double period_s =
      static_cast<double>(period_v) * std::pow(10.0, as_i8(value(d, 0x60C2, 2)));
  if (d.state == DriveState::operation_enabled) {
    d.target_velocity = d.have_target && period_s > 0 ? (rad - d.target_rad) / period_s : 0.0;
    d.target_rad = rad;
    d.have_target = true;
  }
  const double torque_pm = as_i16(value(d, 0x6071, 0));
  const double max_pm = value(d, 0x6072, 0);
  d.target_torque_nm =
      std::fmax(-max_pm, std::fmin(max_pm, torque_pm)) / 1000.0 * d.spec.rated_torque_nm;
  d.velocity_offset =
      static_cast<double>(as_i32(value(d, 0x60B1, 0))) / d.spec.velocity_units_per_rad_s;
  d.torque_offset_nm =
      static_cast<double>(as_i16(value(d, 0x60B2, 0))) / 1000.0 * d.spec.rated_torque_nm;
}

void DriveSimulator::send_tpdo(Drive& d, Pdo& p) noexcept {
  if (!resolve(d, p)) return;
  Frame f{};
  f.can_id = p.cob->value & CAN_SFF_MASK;
  std::size_t at = 0;
  for (std::size_t m = 0; m < p.resolved_count; ++m) {
    put_le(&f.data[at], p.resolved[m]->value, p.resolved[m]->size);
    at += p.resolved[m]->size;
  }
  f.len = static_cast<std::uint8_t>(at);
  const std::uint32_t type = p.type->value;
  if (type >= 254) {  // event-driven: only when the data change
    bool same = p.sent_once && p.len == f.len;
    for (std::size_t b = 0; same && b < at; ++b) same = p.data[b] == f.data[b];
    if (same) return;
  }
  for (std::size_t b = 0; b < at; ++b) p.data[b] = f.data[b];
  p.len = f.len;
  p.sent_once = true;
  send(f);
  ++d.record.tpdos_sent;
}

void DriveSimulator::on_sync(Drive& d, std::int64_t now) noexcept {
  ++d.record.syncs;
  if (d.nmt != NmtState::operational) return;
  for (Pdo& p : d.rpdo) {
    if ((p.cob->value & kPdoInvalid) == 0 && p.pending && p.type->value <= 240) apply_rpdo(d, p);
  }
  // Following error (CSP): beyond the window for longer than the time-out is a fault.
  const std::uint32_t window = value(d, 0x6065, 0);
  const bool csp = as_i8(value(d, 0x6060, 0)) == 8;
  if (d.state == DriveState::operation_enabled && csp && d.have_target && window != 0xFFFFFFFF) {
    const double err =
        std::abs(d.target_rad - d.model.measured_position_rad()) * d.spec.counts_per_rad;
    if (err > static_cast<double>(window)) {
      if (d.following_since_ns < 0) d.following_since_ns = now;
      const std::int64_t limit_ns = static_cast<std::int64_t>(value(d, 0x6066, 0)) * 1'000'000;
      if (now - d.following_since_ns > limit_ns) {
        d.following_error = true;
        raise(d, 0x8611);
        enter(d, DriveState::fault_reaction_active, now, "following error");
      }
    } else {
      d.following_since_ns = -1;
    }
  }
  refresh_inputs(d);
  for (Pdo& p : d.tpdo) {
    if ((p.cob->value & kPdoInvalid) != 0) continue;
    const std::uint32_t type = p.type->value;
    if (type == 0 || type > 240) continue;
    if (++p.syncs >= type) {
      p.syncs = 0;
      send_tpdo(d, p);
    }
  }
}

}  // namespace sketchbot::hal::canopen::sim
