#include "sketchbot/hal/canopen/cia402_backend.hpp"

#include "sketchbot/hal/freshness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sketchbot::hal::canopen {
namespace {

std::int32_t clamp_i32(double x, bool& clamped) noexcept {
  clamped = false;
  if (!(x == x)) return 0;
  if (x > 2147483647.0) {
    clamped = true;
    return 2147483647;
  }
  if (x < -2147483648.0) {
    clamped = true;
    return -2147483647 - 1;
  }
  return static_cast<std::int32_t>(std::llround(x));
}

}  // namespace

const char* to_string(Cia402Mode m) noexcept {
  return m == Cia402Mode::csp ? "cyclic synchronous position (8)"
                              : "cyclic synchronous torque (10)";
}

const char* to_string(Cia402Fault f) noexcept {
  switch (f) {
    case Cia402Fault::none:
      return "none";
    case Cia402Fault::left_enabled:
      return "left Operation enabled";
    case Cia402Fault::emcy:
      return "emergency";
    case Cia402Fault::silent_drive:
      return "silent drive";
    case Cia402Fault::heartbeat_lost:
      return "heartbeat lost";
    case Cia402Fault::nmt_state:
      return "NMT state";
    case Cia402Fault::bus_off:
      return "bus-off";
    case Cia402Fault::non_finite_command:
      return "non-finite command";
    case Cia402Fault::transport:
      return "transport failure";
  }
  return "?";
}

Cia402Backend::Cia402Backend(std::string name, Cia402Options options, can::Transport& transport,
                             Clock& clock, Pacing pacing, std::function<void()> idle)
    : name_(std::move(name)),
      opt_(std::move(options)),
      tx_(transport),
      clock_(clock),
      pacing_(pacing),
      idle_(std::move(idle)),
      sdo_(transport, clock, opt_.sdo_timeout_ns, [this](const can::RxFrame& rx) { handle(rx); }) {}

std::vector<can::Filter> Cia402Backend::filters(const Cia402Options& o) {
  std::vector<can::Filter> f;
  for (const Cia402JointSpec& j : o.joints) {
    for (std::uint32_t id : {tpdo_id(1, j.node), tpdo_id(2, j.node), sdo_response_id(j.node),
                             emcy_id(j.node), heartbeat_id(j.node)}) {
      f.push_back(can::exact_standard_id(id));
    }
  }
  return f;
}

std::string Cia402Backend::who(std::size_t i) const {
  return opt_.joints[i].name + " (node " + std::to_string(opt_.joints[i].node) + ")";
}

void Cia402Backend::latch(Cia402Fault f, int joint) noexcept {
  if (fault_ != Cia402Fault::none) return;  // the first cause is the one reported
  fault_ = f;
  fault_joint_ = joint;
}

std::string Cia402Backend::describe_fault() const {
  if (fault_ == Cia402Fault::none) return "no fault";
  std::string s = fault_joint_ >= 0 ? who(static_cast<std::size_t>(fault_joint_)) + ": "
                                    : std::string(tx_.name()) + ": ";
  switch (fault_) {
    case Cia402Fault::emcy:
      s += "EMCY " + emcy_text(fault_emcy_);
      break;
    case Cia402Fault::left_enabled:
      s += std::string("left Operation enabled, now ") + to_string(fault_state_);
      if (fault_joint_ >= 0 && health_[static_cast<std::size_t>(fault_joint_)].last_emcy != 0) {
        s += " (last EMCY " + emcy_text(health_[static_cast<std::size_t>(fault_joint_)].last_emcy) +
             ")";
      }
      break;
    case Cia402Fault::silent_drive:
      s += "no TPDO for " + std::to_string(opt_.silent_cycles) + " cycles in a row";
      break;
    case Cia402Fault::heartbeat_lost:
      s += "no heartbeat for " + std::to_string(opt_.drive_heartbeat_timeout_ms) + " ms";
      break;
    case Cia402Fault::nmt_state:
      s += std::string("the drive's heartbeat says ") +
           to_string(health_[static_cast<std::size_t>(fault_joint_ < 0 ? 0 : fault_joint_)].nmt) +
           " (it rebooted or was stopped)";
      break;
    default:
      s += to_string(fault_);
  }
  return s;
}

void Cia402Backend::handle(const can::RxFrame& rx) noexcept {
  const can::Frame& f = rx.frame;
  load_.add(f);
  if (can::is_error(f)) {
    ++error_frames_;
    const can::ErrorFrameInfo e = can::decode_error_frame(f);
    if (e.bus_off) {
      bus_off_ = true;
      if (active_) latch(Cia402Fault::bus_off, -1);
    }
    if (e.restarted) bus_off_ = false;
    return;
  }
  if (can::is_extended(f) || can::is_remote(f)) {
    ++unexpected_;
    return;
  }
  const std::uint32_t id = can::frame_id(f);
  for (std::size_t i = 0; i < n_; ++i) {
    const std::uint8_t node = opt_.joints[i].node;
    Cia402JointHealth& h = health_[i];
    if (id == tpdo_id(1, node)) {
      if (f.len != 6) break;
      h.statusword = static_cast<std::uint16_t>(get_le(&f.data[0], 2));
      pos_[i] = static_cast<std::int32_t>(get_le(&f.data[2], 4));
      got1_[i] = true;
      have_state_[i] = true;
      stamp_ns_[i] = rx.stamp_ns;
      ++h.tpdos;
      if (active_ && decode_statusword(h.statusword) != DriveState::operation_enabled &&
          fault_ == Cia402Fault::none) {
        fault_state_ = decode_statusword(h.statusword);
        latch(Cia402Fault::left_enabled, static_cast<int>(i));
      }
      return;
    }
    if (id == tpdo_id(2, node)) {
      if (f.len != 6) break;
      vel_[i] = static_cast<std::int32_t>(get_le(&f.data[0], 4));
      tq_[i] = static_cast<std::int16_t>(get_le(&f.data[4], 2));
      got2_[i] = true;
      return;
    }
    if (id == heartbeat_id(node)) {
      Heartbeat hb;
      if (!decode_heartbeat(f, hb)) break;
      h.nmt = hb.state;
      ++h.heartbeats;
      heartbeat_ns_[i] = rx.stamp_ns;
      if (hb.state == NmtState::boot_up) booted_[i] = true;
      if (active_ && hb.state != NmtState::operational)
        latch(Cia402Fault::nmt_state, static_cast<int>(i));
      return;
    }
    if (id == emcy_id(node)) {
      Emcy e;
      if (!decode_emcy(f, e)) break;
      ++h.emcy;
      h.last_emcy = e.code;
      if (active_ && e.code != 0) {
        fault_emcy_ = e.code;
        latch(Cia402Fault::emcy, static_cast<int>(i));
      }
      return;
    }
  }
  ++unexpected_;
}

void Cia402Backend::heartbeat_if_due(std::int64_t now) noexcept {
  if (now < next_heartbeat_ns_) return;
  const can::Frame hb = heartbeat_frame(opt_.host_node, NmtState::operational);
  if (tx_.send(hb) == can::TxStatus::ok) {
    load_.add(hb);
    ++host_heartbeats_;
  }
  const std::int64_t period = static_cast<std::int64_t>(opt_.host_heartbeat_ms) * 1'000'000;
  next_heartbeat_ns_ =
      next_heartbeat_ns_ + period > now ? next_heartbeat_ns_ + period : now + period;
}

std::int16_t Cia402Backend::to_per_mille(std::size_t i, double motor_nm) noexcept {
  const double pm = rated_nm_[i] > 0 ? motor_nm / rated_nm_[i] * 1000.0 : 0.0;
  const double c = std::fmax(-1000.0, std::fmin(1000.0, pm));
  if (c != pm) ++health_[i].clamped;
  return static_cast<std::int16_t>(std::lround(c));
}

std::int32_t Cia402Backend::clamp_velocity(std::size_t i, double motor_rad_s) noexcept {
  bool clamped = false;
  const std::int32_t v = clamp_i32(motor_rad_s * opt_.joints[i].velocity_units_per_rad_s, clamped);
  if (clamped) ++health_[i].clamped;
  return v;
}

std::int32_t Cia402Backend::to_counts(std::size_t i, double q) noexcept {
  const Cia402JointSpec& j = opt_.joints[i];
  bool clamped = false;
  const std::int32_t c =
      clamp_i32(j.counts_per_rad * (j.direction * j.gear_ratio * q + j.offset_rad), clamped);
  if (clamped) ++health_[i].clamped;
  return c;
}

void Cia402Backend::encode_rpdo(std::size_t i, std::uint16_t cw) noexcept {
  can::Frame& f = rpdo_[i];
  f = can::Frame{};
  f.can_id = rpdo_id(1, opt_.joints[i].node);
  put_le(&f.data[0], cw, 2);
  if (opt_.mode == Cia402Mode::csp) {
    put_le(&f.data[2], static_cast<std::uint32_t>(target_[i]), 4);
    f.len = 6;
  } else {
    put_le(&f.data[2], static_cast<std::uint16_t>(torque_[i]), 2);
    f.len = 4;
  }
  cw_[i] = cw;
  // RPDO2: the velocity and torque offsets (0 until write() sets them).
  can::Frame& o = rpdo2_[i];
  o = can::Frame{};
  o.can_id = rpdo_id(2, opt_.joints[i].node);
  put_le(&o.data[0], static_cast<std::uint32_t>(velocity_offset_[i]), 4);
  put_le(&o.data[4], static_cast<std::uint16_t>(torque_offset_[i]), 2);
  o.len = 6;
}

void Cia402Backend::cycle(bool collect) noexcept {
  for (std::size_t i = 0; i < n_; ++i) {
    got1_[i] = got2_[i] = false;
    for (const can::Frame* f : {&rpdo_[i], opt_.offsets ? &rpdo2_[i] : nullptr}) {
      if (f == nullptr) continue;
      const can::TxStatus s = tx_.send(*f);
      if (s == can::TxStatus::ok) {
        load_.add(*f);
      } else if (s != can::TxStatus::would_block) {
        latch(Cia402Fault::transport, -1);
      }
    }
  }
  const can::Frame sync = sync_frame();
  if (tx_.send(sync) == can::TxStatus::ok) load_.add(sync);
  const std::int64_t now = clock_.now_ns();
  heartbeat_if_due(now);
  if (!collect) return;
  const std::int64_t deadline = now + opt_.reply_timeout_ns;
  can::RxFrame rx;
  while (true) {
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i) all = all && got1_[i] && got2_[i];
    if (all) break;
    const std::int64_t left = deadline - clock_.now_ns();
    const can::RxStatus s = tx_.receive(rx, left > 0 ? left : 0);
    if (s != can::RxStatus::frame) {
      if (s == can::RxStatus::error) latch(Cia402Fault::transport, -1);
      break;
    }
    handle(rx);
  }
}

Status Cia402Backend::write(const JointCommand& cmd) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_ || !active_) return Status::fault;
  for (std::size_t i = 0; i < n_; ++i) {
    const Cia402JointSpec& j = opt_.joints[i];
    if (!std::isfinite(cmd.position_rad[i]) || !std::isfinite(cmd.effort_nm[i]) ||
        !std::isfinite(cmd.kp[i]) || !std::isfinite(cmd.kd[i]) ||
        !std::isfinite(cmd.velocity_rad_s[i]) || !std::isfinite(cmd.model_nm[i])) {
      latch(Cia402Fault::non_finite_command, static_cast<int>(i));
      return Status::fault;
    }
    const double k = j.direction * j.gear_ratio;
    // The offsets: the joint model's torque (per mille of the rated torque, at the motor) and,
    // in CSP, the command's velocity (velocity units at the motor).
    const double model = opt_.offsets ? cmd.model_nm[i] : 0.0;
    torque_offset_[i] = to_per_mille(i, model / k);
    velocity_offset_[i] =
        opt_.mode == Cia402Mode::csp ? clamp_velocity(i, cmd.velocity_rad_s[i] * k) : 0;
    if (opt_.mode == Cia402Mode::csp) {
      target_[i] = to_counts(i, cmd.position_rad[i]);
    } else {
      // The impedance law on the host, from the newest measurement (one cycle old); the
      // model's part goes in the torque offset when the drive takes one.
      const double q = (static_cast<double>(pos_[i]) / j.counts_per_rad - j.offset_rad) / k;
      const double qd = static_cast<double>(vel_[i]) / j.velocity_units_per_rad_s / k;
      const double tau = cmd.kp[i] * (cmd.position_rad[i] - q) +
                         cmd.kd[i] * (cmd.velocity_rad_s[i] - qd) + cmd.effort_nm[i] - model;
      torque_[i] = to_per_mille(i, tau / k);
    }
    encode_rpdo(i, controlword::enable_operation);
  }
  cycle(true);
  for (std::size_t i = 0; i < n_; ++i) {
    if (count_reply(got1_[i] && got2_[i], health_[i].missed, health_[i].consecutive_missed,
                    opt_.silent_cycles)) {
      latch(Cia402Fault::silent_drive, static_cast<int>(i));
    }
  }
  return fault_ != Cia402Fault::none ? Status::fault : Status::ok;
}

Status Cia402Backend::read(JointState& state) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  can::RxFrame rx;
  while (tx_.receive(rx, 0) == can::RxStatus::frame) handle(rx);
  load_.end_cycle();
  ++cycles_;
  const std::int64_t now = clock_.now_ns();
  const std::int64_t hb_limit =
      static_cast<std::int64_t>(opt_.drive_heartbeat_timeout_ms) * 1'000'000;
  StateStamp stamp;
  for (std::size_t i = 0; i < n_; ++i) {
    const Cia402JointSpec& j = opt_.joints[i];
    const double k = j.direction * j.gear_ratio;
    state.position_rad[i] = (static_cast<double>(pos_[i]) / j.counts_per_rad - j.offset_rad) / k;
    state.velocity_rad_s[i] = static_cast<double>(vel_[i]) / j.velocity_units_per_rad_s / k;
    state.effort_nm[i] = static_cast<double>(tq_[i]) / 1000.0 * rated_nm_[i] * k;
    if (active_ && opt_.drive_heartbeat_ms > 0 && now - heartbeat_ns_[i] > hb_limit) {
      latch(Cia402Fault::heartbeat_lost, static_cast<int>(i));
    }
    stamp.add(i, have_state_[i], stamp_ns_[i], health_[i].consecutive_missed == 0);
  }
  const bool degraded = stamp.write(state);
  if (fault_ != Cia402Fault::none) return Status::fault;
  return degraded ? Status::degraded : Status::ok;
}

BackendReport Cia402Backend::report() const {
  BackendReport r;
  if (fault_ != Cia402Fault::none) r.fault = describe_fault();
  r.warnings = warnings_;
  char line[200];
  std::snprintf(line, sizeof line, "bus: load mean %.1f %%, max %.1f %% of %.0f kbit/s",
                load_.mean_percent(), load_.max_percent(), opt_.bitrate_bit_s / 1e3);
  r.lines.emplace_back(line);
  for (std::size_t i = 0; i < n_; ++i) {
    std::snprintf(line, sizeof line, "%s: %s, %s%s%s", who(i).c_str(), to_string(drive_state(i)),
                  to_string(health_[i].nmt), names_[i].empty() ? "" : ", ", names_[i].c_str());
    r.lines.emplace_back(line);
  }
  auto count = [&](const std::string& key, double v) { r.counters.emplace_back(key, v); };
  count("cycles", static_cast<double>(cycles_));
  count("error_frames", static_cast<double>(error_frames_));
  count("unexpected_frames", static_cast<double>(unexpected_));
  count("host_heartbeats", static_cast<double>(host_heartbeats_));
  count("sdo_transfers", static_cast<double>(sdo_.stats().transfers));
  count("bus_load_mean_percent", load_.mean_percent());
  count("bus_load_max_percent", load_.max_percent());
  for (std::size_t i = 0; i < n_; ++i) {
    const std::string& name = opt_.joints[i].name;
    count(name + ".tpdos", static_cast<double>(health_[i].tpdos));
    count(name + ".missed", static_cast<double>(health_[i].missed));
    count(name + ".emcy", static_cast<double>(health_[i].emcy));
    count(name + ".heartbeats", static_cast<double>(health_[i].heartbeats));
    count(name + ".clamped", static_cast<double>(health_[i].clamped));
  }
  return r;
}

}  // namespace sketchbot::hal::canopen
