#include "sketchbot/hal/mit/mit_backend.hpp"

#include "sketchbot/hal/freshness.hpp"

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <ctime>

namespace sketchbot::hal::mit {
namespace {

std::string hex_id(std::uint32_t id) {
  char buf[16];
  std::snprintf(buf, sizeof buf, "0x%03X", id);
  return buf;
}

bool valid(mit::Range r) {
  return std::isfinite(r.min) && std::isfinite(r.max) && r.min < r.max;
}

}  // namespace

const char* to_string(MitFault f) noexcept {
  switch (f) {
    case MitFault::none:
      return "none";
    case MitFault::silent_joint:
      return "silent actuator";
    case MitFault::bus_off:
      return "bus-off";
    case MitFault::saturated_reply:
      return "saturated reply";
    case MitFault::non_finite_command:
      return "non-finite command";
    case MitFault::transport:
      return "transport failure";
  }
  return "?";
}

MitCanBackend::MitCanBackend(std::string name, MitBackendOptions options, can::Transport& transport,
                             const Clock& clock, Pacing pacing)
    : name_(std::move(name)),
      opt_(std::move(options)),
      tx_(transport),
      clock_(clock),
      pacing_(pacing) {}

Result<> MitCanBackend::configure() {
  n_ = opt_.joints.size();
  if (n_ == 0 || n_ > kMaxJoints) {
    return fail(name_ + ": expected 1 to " + std::to_string(kMaxJoints) + " joints, got " +
                std::to_string(n_));
  }
  if (opt_.silent_cycles < 1) return fail(name_ + ": silent_cycles must be >= 1");
  for (std::size_t i = 0; i < n_; ++i) {
    const MitJointSpec& j = opt_.joints[i];
    const std::string who = name_ + ": joint " + j.name + ": ";
    if (j.can_id > CAN_SFF_MASK || j.reply_id > CAN_SFF_MASK) {
      return fail(who + "CAN ids must be standard (0..0x7FF)");
    }
    if (!valid(j.ranges.position_rad) || !valid(j.ranges.velocity_rad_s) ||
        !valid(j.ranges.torque_nm) || !valid(j.ranges.kp) || !valid(j.ranges.kd)) {
      return fail(who + "every actuator range needs min < max");
    }
    if (!(j.gear_ratio > 0) || (j.direction != 1 && j.direction != -1)) {
      return fail(who + "gear ratio must be > 0 and direction ±1");
    }
    for (std::size_t k = 0; k < i; ++k) {
      const MitJointSpec& o = opt_.joints[k];
      if (o.can_id == j.can_id) {
        return fail(who + "CAN id " + hex_id(j.can_id) + " is also " + o.name + "'s");
      }
      // Replies on one id are told apart by byte 0 (the id's low byte; damiao: low nibble).
      const std::uint32_t mask =
          (j.variant == mit::MitVariant::damiao || o.variant == mit::MitVariant::damiao) ? 0x0F
                                                                                         : 0xFF;
      if (o.reply_id == j.reply_id && (o.can_id & mask) == (j.can_id & mask)) {
        return fail(who + "its replies on " + hex_id(j.reply_id) + " could not be told from " +
                    o.name + "'s (same id in byte 0)");
      }
    }
  }
  // Slots: the k-th joint of every reply-id group goes in slot k.
  std::vector<std::vector<std::size_t>> groups;
  std::vector<std::uint32_t> group_ids;
  for (std::size_t i = 0; i < n_; ++i) {
    std::size_t g = 0;
    while (g < group_ids.size() && group_ids[g] != opt_.joints[i].reply_id) ++g;
    if (g == group_ids.size()) {
      group_ids.push_back(opt_.joints[i].reply_id);
      groups.emplace_back();
    }
    groups[g].push_back(i);
  }
  slots_.clear();
  for (const auto& grp : groups) {
    for (std::size_t k = 0; k < grp.size(); ++k) {
      if (slots_.size() <= k) {
        slots_.emplace_back();
        slots_[k].reserve(groups.size());
      }
      slots_[k].push_back(grp[k]);
    }
  }
  bus_ = MitBusHealth{};
  bus_.load = can::BusLoadMeter(opt_.bitrate_bit_s, opt_.period_s);
  health_ = {};
  configured_ = true;
  return ok();
}

void MitCanBackend::latch(MitFault f, int joint) noexcept {
  if (fault_ != MitFault::none) return;  // the first cause is the one reported
  fault_ = f;
  fault_joint_ = joint;
}

std::string MitCanBackend::describe_fault() const {
  if (fault_ == MitFault::none) return "no fault";
  std::string s;
  if (fault_joint_ >= 0) {
    const MitJointSpec& j = opt_.joints[static_cast<std::size_t>(fault_joint_)];
    s = j.name + " (CAN id " + hex_id(j.can_id) + "): ";
  } else {
    s = std::string(tx_.name()) + ": ";
  }
  switch (fault_) {
    case MitFault::silent_joint:
      s += "no reply for " + std::to_string(opt_.silent_cycles) + " cycles in a row";
      break;
    case MitFault::saturated_reply:
      s += "reply position or velocity at the end of its code range (outside the actuator's range)";
      break;
    default:
      s += to_string(fault_);
  }
  return s;
}

void MitCanBackend::handle(const can::RxFrame& rx) noexcept {
  const can::Frame& f = rx.frame;
  bus_.load.add(f);
  if (can::is_error(f)) {
    ++bus_.error_frames;
    const can::ErrorFrameInfo e = can::decode_error_frame(f);
    if (e.bus_off) {
      ++bus_.bus_off_events;
      bus_.bus_off = true;
      latch(MitFault::bus_off, -1);
    }
    if (e.restarted) {
      ++bus_.restarts;
      bus_.bus_off = false;
    }
    if (e.error_passive) ++bus_.error_passive;
    return;
  }
  if (can::is_extended(f) || can::is_remote(f)) {
    ++bus_.parse_errors;
    return;
  }
  const std::uint32_t id = can::frame_id(f);
  bool on_reply_id = false;
  for (std::size_t i = 0; i < n_; ++i) {
    const MitJointSpec& j = opt_.joints[i];
    if (j.reply_id != id) continue;
    on_reply_id = true;
    if (f.len < 1) break;
    const bool damiao = j.variant == mit::MitVariant::damiao;
    const std::uint32_t mask = damiao ? 0x0F : 0xFF;
    if ((f.data[0] & mask) != (j.can_id & mask)) continue;
    mit::MitReply r;
    if (mit::decode_reply(f, j.ranges, j.variant, r) != mit::DecodeStatus::ok) {
      ++bus_.parse_errors;
      return;
    }
    if (!pending_[i]) {
      ++health_[i].late;
      return;
    }
    pending_[i] = false;
    answered_[i] = true;
    last_[i] = r;
    have_state_[i] = true;
    stamp_ns_[i] = rx.stamp_ns;
    ++health_[i].replies;
    health_[i].has_temperature = r.has_temperature;
    health_[i].temperature_c = r.temperature_c;
    health_[i].has_error_code = r.has_error_code;
    health_[i].error_code = r.error_code;
    if (r.saturated()) latch(MitFault::saturated_reply, static_cast<int>(i));
    return;
  }
  if (on_reply_id && f.len < 6) {
    ++bus_.parse_errors;
  } else {
    ++bus_.unexpected;
  }
}

void MitCanBackend::exchange(const std::vector<std::size_t>& slot,
                             std::int64_t timeout_ns) noexcept {
  std::size_t waiting = 0;
  for (std::size_t i : slot) {
    answered_[i] = false;
    const can::TxStatus s = tx_.send(frames_[i]);
    if (s == can::TxStatus::ok) {
      bus_.load.add(frames_[i]);
      pending_[i] = true;
      ++waiting;
    } else if (s == can::TxStatus::would_block) {
      ++health_[i].would_block;  // a missed cycle for this joint, never a spin
    } else {
      latch(MitFault::transport, -1);
    }
  }
  const std::int64_t deadline = clock_.now_ns() + timeout_ns;
  can::RxFrame rx;
  while (waiting > 0) {
    // On a virtual clock `left` stays the whole timeout: the in-process bus answers within
    // send() or not at all, and its receive() returns at once when nothing is queued.
    const std::int64_t left = deadline - clock_.now_ns();
    const can::RxStatus s = tx_.receive(rx, left > 0 ? left : 0);
    if (s != can::RxStatus::frame) {
      if (s == can::RxStatus::error) latch(MitFault::transport, -1);
      break;
    }
    handle(rx);
    waiting = 0;
    for (std::size_t i : slot) waiting += pending_[i] ? 1 : 0;
  }
  for (std::size_t i : slot) pending_[i] = false;  // what did not come is late from now on
}

Status MitCanBackend::write(const JointCommand& cmd) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  for (std::size_t i = 0; i < n_; ++i) {
    const MitJointSpec& j = opt_.joints[i];
    const double k = j.direction * j.gear_ratio;
    const mit::MitCommand c{k * cmd.position_rad[i] + j.offset_rad, k * cmd.velocity_rad_s[i],
                            cmd.kp[i] / (j.gear_ratio * j.gear_ratio),
                            cmd.kd[i] / (j.gear_ratio * j.gear_ratio), cmd.effort_nm[i] / k};
    const mit::EncodeResult r = mit::encode_command(j.can_id, c, j.ranges, frames_[i]);
    if (!r.ok) {
      latch(MitFault::non_finite_command, static_cast<int>(i));
      return Status::fault;
    }
    if (r.clamped != 0) ++health_[i].clamped;
  }
  for (const auto& slot : slots_) exchange(slot, opt_.reply_timeout_ns);
  for (std::size_t i = 0; i < n_; ++i) {
    if (count_reply(answered_[i], health_[i].missed, health_[i].consecutive_missed,
                    opt_.silent_cycles)) {
      latch(MitFault::silent_joint, static_cast<int>(i));
    }
  }
  return fault_ != MitFault::none ? Status::fault : Status::ok;
}

Status MitCanBackend::read(JointState& state) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  can::RxFrame rx;
  while (tx_.receive(rx, 0) == can::RxStatus::frame) handle(rx);
  bus_.load.end_cycle();
  ++bus_.cycles;
  StateStamp stamp;
  for (std::size_t i = 0; i < n_; ++i) {
    const MitJointSpec& j = opt_.joints[i];
    const double k = j.direction * j.gear_ratio;
    const mit::MitReply& r = last_[i];
    state.position_rad[i] = (r.position_rad - j.offset_rad) / k;
    state.velocity_rad_s[i] = r.velocity_rad_s / k;
    state.effort_nm[i] = r.torque_nm * k;
    stamp.add(i, have_state_[i], stamp_ns_[i], health_[i].consecutive_missed == 0);
  }
  const bool degraded = stamp.write(state);
  if (fault_ != MitFault::none) return Status::fault;
  return degraded ? Status::degraded : Status::ok;
}

Result<> MitCanBackend::special_all(mit::MitSpecial s, const char* what) {
  for (std::size_t i = 0; i < n_; ++i) frames_[i] = mit::make_special(opt_.joints[i].can_id, s);
  for (const auto& slot : slots_) exchange(slot, opt_.activate_timeout_ns);
  std::string missing;
  for (std::size_t i = 0; i < n_; ++i) {
    if (!answered_[i]) {
      if (!missing.empty()) missing += ", ";
      missing += opt_.joints[i].name + " (CAN id " + hex_id(opt_.joints[i].can_id) + ")";
    }
  }
  if (!missing.empty()) {
    return fail(name_ + " on " + std::string(tx_.name()) + ": no reply to '" + what + "' within " +
                std::to_string(opt_.activate_timeout_ns / 1'000'000) + " ms from " + missing);
  }
  return ok();
}

Result<> MitCanBackend::activate() {
  if (!configured_) return fail(name_ + ": activate() before configure()");
  fault_ = MitFault::none;
  fault_joint_ = -1;
  have_state_ = {};
  for (auto& h : health_) h.consecutive_missed = 0;
  Result<> r = special_all(mit::MitSpecial::enter_motor_mode, "enter motor mode");
  if (r.ok() && fault_ != MitFault::none) return fail(describe_fault());
  return r;
}

Result<> MitCanBackend::deactivate() {
  if (!configured_) return ok();
  return special_all(mit::MitSpecial::exit_motor_mode, "exit motor mode");
}

Result<> MitCanBackend::set_zero(std::size_t joint) {
  if (!configured_ || joint >= n_) return fail(name_ + ": no such joint");
  const MitJointSpec& j = opt_.joints[joint];
  for (mit::MitSpecial s : {mit::MitSpecial::exit_motor_mode, mit::MitSpecial::set_zero}) {
    frames_[joint] = mit::make_special(j.can_id, s);
    exchange({joint}, opt_.activate_timeout_ns);
    if (!answered_[joint]) {
      return fail(name_ + ": " + j.name + " did not answer '" + to_string(s) + "'");
    }
  }
  return ok();
}

BackendReport MitCanBackend::report() const {
  BackendReport r;
  if (fault_ != MitFault::none) r.fault = describe_fault();
  char line[160];
  std::snprintf(line, sizeof line, "bus: load mean %.1f %%, max %.1f %% of %.0f kbit/s",
                bus_.load.mean_percent(), bus_.load.max_percent(), opt_.bitrate_bit_s / 1e3);
  r.lines.emplace_back(line);
  auto count = [&](const char* key, std::uint64_t v) {
    r.counters.emplace_back(key, static_cast<double>(v));
  };
  count("cycles", bus_.cycles);
  count("parse_errors", bus_.parse_errors);
  count("unexpected_frames", bus_.unexpected);
  count("error_frames", bus_.error_frames);
  count("bus_off_events", bus_.bus_off_events);
  r.counters.emplace_back("bus_load_mean_percent", bus_.load.mean_percent());
  r.counters.emplace_back("bus_load_max_percent", bus_.load.max_percent());
  for (std::size_t i = 0; i < n_; ++i) {
    const std::string& name = opt_.joints[i].name;
    r.counters.emplace_back(name + ".replies", static_cast<double>(health_[i].replies));
    r.counters.emplace_back(name + ".missed", static_cast<double>(health_[i].missed));
    r.counters.emplace_back(name + ".late", static_cast<double>(health_[i].late));
    r.counters.emplace_back(name + ".clamped", static_cast<double>(health_[i].clamped));
  }
  return r;
}

}  // namespace sketchbot::hal::mit
