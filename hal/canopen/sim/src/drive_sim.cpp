#include "sketchbot/hal/canopen/sim/drive_sim.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>

namespace sketchbot::hal::canopen::sim {
namespace {

using can::Frame;

std::int32_t as_i32(std::uint32_t v) noexcept {
  return static_cast<std::int32_t>(v);
}
std::int16_t as_i16(std::uint32_t v) noexcept {
  return static_cast<std::int16_t>(static_cast<std::uint16_t>(v));
}
std::int8_t as_i8(std::uint32_t v) noexcept {
  return static_cast<std::int8_t>(static_cast<std::uint8_t>(v));
}
std::uint32_t raw(std::int64_t v, std::size_t bytes) noexcept {
  const std::uint64_t u = static_cast<std::uint64_t>(v);
  return bytes >= 4 ? static_cast<std::uint32_t>(u)
                    : static_cast<std::uint32_t>(u & ((1ull << (8 * bytes)) - 1));
}
std::int64_t saturate_i32(double x) noexcept {
  if (!(x == x)) return 0;
  if (x > 2147483647.0) return 2147483647;
  if (x < -2147483648.0) return -2147483647 - 1;
  return static_cast<std::int64_t>(std::llround(x));
}

}  // namespace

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

void DriveSimulator::build_dictionary(Drive& d) {
  const std::uint8_t n = d.spec.node;
  Entry absent_entry;  // what an absent object's add() returns: written to, then dropped
  auto add = [&](std::uint16_t index, std::uint8_t sub, std::uint8_t size, Access a,
                 std::uint32_t v, bool mappable = false) -> Entry* {
    if (d.entries == kEntries) std::abort();  // the table is sized for this dictionary
    const auto& absent = d.spec.absent_objects;
    if (std::find(absent.begin(), absent.end(), index) != absent.end()) return &absent_entry;
    Entry& e = d.od[d.entries++];
    e = Entry{index, sub, size, a, mappable, v, v};
    return &e;
  };
  add(0x1000, 0, 4, ro, d.spec.device_type);
  add(0x1001, 0, 1, ro, 0);
  add(0x1008, 0, 0, ro, 0);  // the device name, a visible string
  add(0x1016, 0, 1, ro, 1);
  add(0x1016, 1, 4, rw, 0);
  add(0x1017, 0, 2, rw, 0);
  add(0x1018, 0, 1, ro, 2);
  add(0x1018, 1, 4, ro, 0x00000000);  // vendor id: none registered
  add(0x1018, 2, 4, ro, 0x0000402D);  // product code
  for (int k = 0; k < 4; ++k) {
    const auto ku = static_cast<std::uint16_t>(k);
    Pdo& r = d.rpdo[static_cast<std::size_t>(k)];
    Pdo& t = d.tpdo[static_cast<std::size_t>(k)];
    // RPDO1 valid; RPDO2..4 valid too, as many drives ship them.
    r.cob = add(static_cast<std::uint16_t>(0x1400 + ku), 1, 4, rw, rpdo_id(k + 1, n));
    r.type = add(static_cast<std::uint16_t>(0x1400 + ku), 2, 1, rw, 255);
    r.count = add(static_cast<std::uint16_t>(0x1600 + ku), 0, 1, rw, 0);
    for (std::uint8_t s = 0; s < kMaxMapped; ++s) {
      r.map[s] =
          add(static_cast<std::uint16_t>(0x1600 + ku), static_cast<std::uint8_t>(s + 1), 4, rw, 0);
    }
    t.cob = add(static_cast<std::uint16_t>(0x1800 + ku), 1, 4, rw, tpdo_id(k + 1, n));
    t.type = add(static_cast<std::uint16_t>(0x1800 + ku), 2, 1, rw, 255);
    t.count = add(static_cast<std::uint16_t>(0x1A00 + ku), 0, 1, rw, 0);
    for (std::uint8_t s = 0; s < kMaxMapped; ++s) {
      t.map[s] =
          add(static_cast<std::uint16_t>(0x1A00 + ku), static_cast<std::uint8_t>(s + 1), 4, rw, 0);
    }
  }
  // The drive's own defaults: not what the host wants (see the header).
  d.rpdo[0].count->value = d.rpdo[0].count->initial = 1;
  d.rpdo[0].map[0]->value = d.rpdo[0].map[0]->initial = pdo_map_entry(0x6040, 0, 16);
  d.rpdo[1].count->value = d.rpdo[1].count->initial = 2;
  d.rpdo[1].map[0]->value = d.rpdo[1].map[0]->initial = pdo_map_entry(0x6040, 0, 16);
  d.rpdo[1].map[1]->value = d.rpdo[1].map[1]->initial = pdo_map_entry(0x607A, 0, 32);
  d.tpdo[0].count->value = d.tpdo[0].count->initial = 1;
  d.tpdo[0].map[0]->value = d.tpdo[0].map[0]->initial = pdo_map_entry(0x6041, 0, 16);
  d.tpdo[1].count->value = d.tpdo[1].count->initial = 2;
  d.tpdo[1].map[0]->value = d.tpdo[1].map[0]->initial = pdo_map_entry(0x6041, 0, 16);
  d.tpdo[1].map[1]->value = d.tpdo[1].map[1]->initial = pdo_map_entry(0x6064, 0, 32);
  add(0x6007, 0, 2, rw, 1);  // abort connection option: fault
  add(0x603F, 0, 2, ro, 0);
  add(0x6040, 0, 2, rw, 0, true);
  add(0x6041, 0, 2, ro, 0, true);
  add(0x605A, 0, 2, rw, 2);  // quick stop option: quick-stop ramp, then switch on disabled
  add(0x6060, 0, 1, rw, 1);  // profile position
  add(0x6061, 0, 1, ro, 1, true);
  add(0x6064, 0, 4, ro, 0, true);
  add(0x6065, 0, 4, rw, 0xFFFFFFFF);  // following error window: off
  add(0x6066, 0, 2, rw, 0);
  add(0x606C, 0, 4, ro, 0, true);
  add(0x6071, 0, 2, rw, 0, true);
  add(0x6072, 0, 2, rw, 1000);
  add(0x6076, 0, 4, ro,
      static_cast<std::uint32_t>(std::llround(d.spec.rated_torque_nm * 1000.0)));  // mN·m
  add(0x6077, 0, 2, ro, 0, true);
  add(0x607A, 0, 4, rw, 0, true);
  add(0x607D, 0, 1, ro, 2);
  add(0x607D, 1, 4, rw, 0x80000000);  // software position limits: the whole range
  add(0x607D, 2, 4, rw, 0x7FFFFFFF);
  add(0x607F, 0, 4, rw, 0xFFFFFFFF);
  add(0x60C2, 0, 1, ro, 2);
  add(0x60C2, 1, 1, rw, 1);
  add(0x60C2, 2, 1, rw, raw(-3, 1));
  add(0x6502, 0, 4, ro, d.spec.supported_modes);
}

DriveSimulator::Entry* DriveSimulator::find(Drive& d, std::uint16_t index,
                                            std::uint8_t sub) noexcept {
  for (std::size_t i = 0; i < d.entries; ++i) {
    if (d.od[i].index == index && d.od[i].sub == sub) return &d.od[i];
  }
  return nullptr;
}

const DriveSimulator::Entry* DriveSimulator::find(const Drive& d, std::uint16_t index,
                                                  std::uint8_t sub) const noexcept {
  for (std::size_t i = 0; i < d.entries; ++i) {
    if (d.od[i].index == index && d.od[i].sub == sub) return &d.od[i];
  }
  return nullptr;
}

std::uint32_t DriveSimulator::value(Drive& d, std::uint16_t index, std::uint8_t sub) noexcept {
  const Entry* e = find(d, index, sub);
  return e != nullptr ? e->value : 0;
}

bool DriveSimulator::object(std::size_t i, ObjectAddress o, std::uint32_t& v) const noexcept {
  const Entry* e = find(drives_[i], o.index, o.sub);
  if (e == nullptr) return false;
  v = e->value;
  return true;
}

bool DriveSimulator::set_object(std::size_t i, ObjectAddress o, std::uint32_t v) noexcept {
  Entry* e = find(drives_[i], o.index, o.sub);
  if (e == nullptr) return false;
  e->value = v;
  return true;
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
        l.t_ff = d.target_torque_nm;
      } else if (d.have_target) {
        l.p_des = d.target_rad;
        l.v_des = d.target_velocity;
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

std::uint32_t DriveSimulator::sdo_write(Drive& d, Entry& e, std::uint32_t v,
                                        std::size_t len) noexcept {
  if (e.access == ro) return abort_code::read_only;
  if (e.size == 0 || len != e.size) return abort_code::length_mismatch;
  const std::uint16_t idx = e.index;
  // PDO communication and mapping rules (CiA 301 §7.5.2.35-38).
  for (int dir = 0; dir < 2; ++dir) {
    for (Pdo& p : dir == 0 ? d.rpdo : d.tpdo) {
      const bool valid = (p.cob->value & kPdoInvalid) == 0;
      if (&e == p.cob) {
        if (valid && (v & kPdoInvalid) == 0 &&
            (v & CAN_SFF_MASK) != (p.cob->value & CAN_SFF_MASK)) {
          return abort_code::bad_value;  // a valid PDO's id cannot change
        }
        if ((v & kPdoInvalid) == 0 && !resolve(d, p)) return abort_code::incompatible;
      } else if (&e == p.count) {
        if (valid) return abort_code::incompatible;  // remap only an invalid PDO
        if (v > kMaxMapped) return abort_code::pdo_too_long;
        std::size_t bits = 0;
        for (std::uint32_t s = 0; s < v; ++s) {
          const std::uint32_t m = p.map[s]->value;
          const Entry* t =
              find(d, static_cast<std::uint16_t>(m >> 16), static_cast<std::uint8_t>(m >> 8));
          if (t == nullptr || !t->mappable || (m & 0xFF) != t->size * 8u) {
            return abort_code::not_mappable;
          }
          bits += m & 0xFF;
        }
        if (bits > 64) return abort_code::pdo_too_long;
      } else {
        for (Entry* m : p.map) {
          if (&e != m) continue;
          if (valid || p.count->value != 0) return abort_code::incompatible;
          const Entry* t =
              find(d, static_cast<std::uint16_t>(v >> 16), static_cast<std::uint8_t>(v >> 8));
          if (v != 0 && (t == nullptr || !t->mappable || (v & 0xFF) != t->size * 8u)) {
            return abort_code::not_mappable;
          }
        }
      }
    }
  }
  if (idx == 0x6060) {
    const std::int8_t mode = as_i8(v);
    if (mode < 1 || mode > 31 || (d.spec.supported_modes & (1u << (mode - 1))) == 0) {
      return abort_code::bad_value;
    }
  }
  if (idx == 0x6007 && as_i16(v) > 3) return abort_code::bad_value;
  if (idx == 0x1016 && e.sub == 1) {
    d.host_seen_ns = -1;  // monitoring restarts at the next heartbeat
    d.heartbeat_lost = false;
  }
  e.value = v;
  return 0;
}

void DriveSimulator::handle_sdo(Drive& d, const Frame& f) noexcept {
  ++d.record.sdo_requests;
  const std::uint8_t n = d.spec.node;
  const SdoMessage m = decode_sdo_request(f);
  auto abort = [&](ObjectAddress o, std::uint32_t code) {
    send(sdo_abort(n, o, code, true));
    ++d.record.sdo_aborts_sent;
    d.sdo_upload = d.sdo_download = false;
  };
  const std::string& name = d.spec.device_name;
  switch (m.kind) {
    case SdoKind::upload_initiate: {
      Entry* e = find(d, m.object.index, m.object.sub);
      if (e == nullptr) {
        bool index_exists = false;
        for (std::size_t i = 0; i < d.entries; ++i) index_exists |= d.od[i].index == m.object.index;
        abort(m.object, index_exists ? abort_code::no_sub : abort_code::no_object);
        return;
      }
      if (e->size == 0) {  // the device name: segmented
        d.sdo_entry = e;
        d.sdo_upload = true;
        d.sdo_toggle = false;
        d.sdo_pos = 0;
        send(sdo_upload_initiate_segmented(n, m.object, static_cast<std::uint32_t>(name.size())));
        return;
      }
      if (e->index == 0x6041 || e->index == 0x6064 || e->index == 0x606C || e->index == 0x6077) {
        refresh_inputs(d);
      }
      std::uint8_t b[4];
      put_le(b, e->value, e->size);
      send(sdo_upload_expedited(n, m.object, std::span<const std::uint8_t>(b, e->size)));
      return;
    }
    case SdoKind::upload_segment_request: {
      if (!d.sdo_upload) {
        abort(m.object, abort_code::bad_command);
        return;
      }
      if (m.toggle != d.sdo_toggle) {
        abort(d.sdo_entry ? ObjectAddress{d.sdo_entry->index, d.sdo_entry->sub} : m.object,
              abort_code::toggle_bit);
        return;
      }
      const std::size_t left = name.size() - d.sdo_pos;
      const std::size_t k = left < 7 ? left : 7;
      const bool last = k == left;
      send(
          sdo_upload_segment(n, d.sdo_toggle,
                             std::span<const std::uint8_t>(
                                 reinterpret_cast<const std::uint8_t*>(name.data()) + d.sdo_pos, k),
                             last));
      d.sdo_pos += static_cast<std::uint32_t>(k);
      d.sdo_toggle = !d.sdo_toggle;
      if (last) d.sdo_upload = false;
      return;
    }
    case SdoKind::download_initiate: {
      Entry* e = find(d, m.object.index, m.object.sub);
      if (e == nullptr) {
        abort(m.object, abort_code::no_object);
        return;
      }
      if (m.expedited) {
        const std::uint32_t code = sdo_write(d, *e, get_le(m.data, m.length), m.length);
        if (code != 0) {
          abort(m.object, code);
        } else {
          send(sdo_download_initiate_ack(n, m.object));
        }
        return;
      }
      if (e->access == ro) {
        abort(m.object, abort_code::read_only);
        return;
      }
      if (m.size_indicated && m.size != e->size) {
        abort(m.object, abort_code::length_mismatch);
        return;
      }
      d.sdo_entry = e;
      d.sdo_download = true;
      d.sdo_toggle = false;
      d.sdo_pos = 0;
      d.sdo_size = m.size_indicated ? m.size : e->size;
      send(sdo_download_initiate_ack(n, m.object));
      return;
    }
    case SdoKind::download_segment: {
      if (!d.sdo_download || d.sdo_entry == nullptr) {
        abort(m.object, abort_code::bad_command);
        return;
      }
      const ObjectAddress o{d.sdo_entry->index, d.sdo_entry->sub};
      if (m.toggle != d.sdo_toggle) {
        abort(o, abort_code::toggle_bit);
        return;
      }
      if (d.sdo_pos + m.length > sizeof d.sdo_buf) {
        abort(o, abort_code::length_mismatch);
        return;
      }
      for (std::uint8_t i = 0; i < m.length; ++i) d.sdo_buf[d.sdo_pos + i] = m.data[i];
      d.sdo_pos += m.length;
      if (m.last) {
        d.sdo_download = false;
        const std::uint32_t code =
            d.sdo_pos > 4 ? abort_code::length_mismatch
                          : sdo_write(d, *d.sdo_entry, get_le(d.sdo_buf, d.sdo_pos), d.sdo_pos);
        if (code != 0) {
          abort(o, code);
          return;
        }
      }
      send(sdo_download_segment_ack(n, d.sdo_toggle));
      d.sdo_toggle = !d.sdo_toggle;
      return;
    }
    case SdoKind::abort:
      d.sdo_upload = d.sdo_download = false;
      return;
    default:
      abort(m.object, abort_code::bad_command);
      return;
  }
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
