#include "sketchbot/hal/canopen/cia402_backend.hpp"

#include "sketchbot/hal/freshness.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sketchbot::hal::canopen {
namespace {

// 0x60C2: the period as value × 10^exponent, value 1..255, with the exponent that holds it
// exactly (10 ms = 10 × 10^-3, 2.5 ms = 25 × 10^-4). False when none does.
bool interpolation_period(double period_s, std::uint32_t& value, int& exponent) {
  exponent = -3;
  double mantissa = period_s * 1e3;
  while (exponent > -6 && std::abs(mantissa - std::round(mantissa)) > 1e-6 * mantissa) {
    --exponent;
    mantissa *= 10;
  }
  while (std::round(mantissa) > 255 && exponent < 0) {
    ++exponent;
    mantissa /= 10;
  }
  value = static_cast<std::uint32_t>(std::lround(mantissa));
  return value >= 1 && value <= 255 &&
         std::abs(value * std::pow(10.0, exponent) - period_s) <= 1e-9;
}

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

std::uint32_t u32_of(std::int64_t v) noexcept {
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(v));
}

std::string hex4(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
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
}

void Cia402Backend::cycle(bool collect) noexcept {
  for (std::size_t i = 0; i < n_; ++i) {
    got1_[i] = got2_[i] = false;
    const can::TxStatus s = tx_.send(rpdo_[i]);
    if (s == can::TxStatus::ok) {
      load_.add(rpdo_[i]);
    } else if (s != can::TxStatus::would_block) {
      latch(Cia402Fault::transport, -1);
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
        !std::isfinite(cmd.velocity_rad_s[i])) {
      latch(Cia402Fault::non_finite_command, static_cast<int>(i));
      return Status::fault;
    }
    if (opt_.mode == Cia402Mode::csp) {
      target_[i] = to_counts(i, cmd.position_rad[i]);
    } else {
      // The impedance law on the host, from the newest measurement (one cycle old).
      const double k = j.direction * j.gear_ratio;
      const double q = (static_cast<double>(pos_[i]) / j.counts_per_rad - j.offset_rad) / k;
      const double qd = static_cast<double>(vel_[i]) / j.velocity_units_per_rad_s / k;
      const double tau = cmd.kp[i] * (cmd.position_rad[i] - q) +
                         cmd.kd[i] * (cmd.velocity_rad_s[i] - qd) + cmd.effort_nm[i];
      const double pm = rated_nm_[i] > 0 ? tau / k / rated_nm_[i] * 1000.0 : 0.0;
      const double c = std::fmax(-1000.0, std::fmin(1000.0, pm));
      if (c != pm) ++health_[i].clamped;
      torque_[i] = static_cast<std::int16_t>(std::lround(c));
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

void Cia402Backend::wait_ns(std::int64_t ns) {
  const std::int64_t until = clock_.now_ns() + ns;
  can::RxFrame rx;
  while (true) {
    if (idle_) idle_();
    while (tx_.receive(rx, 0) == can::RxStatus::frame) handle(rx);
    const std::int64_t left = until - clock_.now_ns();
    if (left <= 0) break;
    if (clock_.is_virtual()) {
      clock_.sleep_until_ns(until);
    } else if (tx_.receive(rx, left) == can::RxStatus::frame) {
      handle(rx);
    }
  }
}

Result<> Cia402Backend::wait_boot(std::int64_t deadline_ns) {
  while (true) {
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i) all = all && booted_[i];
    if (all) return ok();
    if (clock_.now_ns() >= deadline_ns) break;
    wait_ns(1'000'000);
  }
  std::string missing;
  for (std::size_t i = 0; i < n_; ++i) {
    if (booted_[i]) continue;
    if (!missing.empty()) missing += ", ";
    missing += who(i);
  }
  return fail(name_ + " on " + std::string(tx_.name()) + ": no boot-up (heartbeat 0x00) within " +
              std::to_string(opt_.boot_timeout_ns / 1'000'000) +
              " ms of NMT reset communication from " + missing +
              "; is the drive powered, on this bus, at that node id?");
}

Result<> Cia402Backend::configure() {
  n_ = opt_.joints.size();
  configured_ = false;
  active_ = false;
  if (n_ == 0 || n_ > kMaxJoints) {
    return fail(name_ + ": expected 1 to " + std::to_string(kMaxJoints) + " drives, got " +
                std::to_string(n_));
  }
  for (std::size_t i = 0; i < n_; ++i) {
    const Cia402JointSpec& j = opt_.joints[i];
    if (j.node < 1 || j.node > kMaxNode)
      return fail(name_ + ": " + j.name + ": node id must be 1..127");
    if (j.node == opt_.host_node) {
      return fail(name_ + ": " + who(i) + " has the host's node id " +
                  std::to_string(opt_.host_node));
    }
    for (std::size_t k = 0; k < i; ++k) {
      if (opt_.joints[k].node == j.node) {
        return fail(name_ + ": node id " + std::to_string(j.node) + " is both " +
                    opt_.joints[k].name + "'s and " + j.name + "'s");
      }
    }
    if (!(j.counts_per_rad > 0) || !(j.velocity_units_per_rad_s > 0) || !(j.gear_ratio > 0) ||
        (j.direction != 1 && j.direction != -1)) {
      return fail(name_ + ": " + who(i) +
                  ": counts_per_rad, velocity units and gear ratio must be > 0, direction ±1");
    }
  }
  load_ = can::BusLoadMeter(opt_.bitrate_bit_s, opt_.period_s);
  health_ = {};
  booted_ = {};
  have_state_ = {};
  names_.assign(n_, "");
  warnings_.clear();
  fault_ = Cia402Fault::none;
  fault_joint_ = -1;
  // Every drive from a known start: reset communication, then its boot-up.
  can::RxFrame rx;
  while (tx_.receive(rx, 0) == can::RxStatus::frame) handle(rx);
  for (std::size_t i = 0; i < n_; ++i) {
    if (tx_.send(nmt_frame(NmtCommand::reset_communication, opt_.joints[i].node)) !=
        can::TxStatus::ok) {
      return fail(name_ + ": cannot send on " + std::string(tx_.name()));
    }
  }
  if (Result<> r = wait_boot(clock_.now_ns() + opt_.boot_timeout_ns); !r) return r;
  for (std::size_t i = 0; i < n_; ++i) {
    if (Result<> r = configure_drive(i); !r) return with_context(name_ + ": " + who(i) + ": ", r);
  }
  configured_ = true;
  return ok();
}

Result<> Cia402Backend::configure_drive(std::size_t i) {
  const Cia402JointSpec& j = opt_.joints[i];
  const std::uint8_t n = j.node;
  auto type = sdo_.read(n, {0x1000, 0}, 4, "device type");
  if (!type) return Error{type.error()};
  if ((*type & 0xFFFF) != 402) {
    return fail("object 0x1000 (device type) is " + hex4(*type) +
                ": not a CiA 402 drive (its low 16 bits would be 402)");
  }
  if (auto name = sdo_.upload(n, {0x1008, 0}, "manufacturer device name")) {
    names_[i].assign(name->begin(), name->end());
  } else if (sdo_.last_abort() == 0) {
    return Error{name.error()};  // a timeout, not a missing object
  }
  const auto mode = static_cast<std::uint8_t>(opt_.mode);
  if (auto modes = sdo_.read(n, {0x6502, 0}, 4, "supported drive modes")) {
    if ((*modes & (1u << (mode - 1))) == 0) {
      return fail(std::string("object 0x6502 (supported drive modes) does not offer ") +
                  to_string(opt_.mode));
    }
  } else if (sdo_.last_abort() == 0) {
    return Error{modes.error()};
  }
  const double cpr = j.counts_per_rad * j.gear_ratio;
  auto shaft_counts = [&](double q) {
    return static_cast<std::int64_t>(
        std::llround(j.counts_per_rad * (j.direction * j.gear_ratio * q + j.offset_rad)));
  };
  std::int64_t lo = shaft_counts(j.min_rad), hi = shaft_counts(j.max_rad);
  if (lo > hi) std::swap(lo, hi);
  int exponent = -3;
  std::uint32_t period_value = 0;
  if (!interpolation_period(opt_.period_s, period_value, exponent)) {
    return fail("the loop period " + std::to_string(opt_.period_s) +
                " s cannot be written to 0x60C2 (interpolation period) as 1..255 × 10^n s");
  }
  // 0x6065 and 0x607F are unsigned 32-bit counts: a value beyond that is a set-up error, not
  // a wrapped number.
  const double window = std::round(j.following_error_rad * cpr);
  const double vmax = std::round(j.max_speed_rad_s * j.gear_ratio * j.velocity_units_per_rad_s);
  for (const auto& [v, what] : {std::pair{window, "0x6065 (following error window)"},
                                std::pair{vmax, "0x607F (max profile velocity)"}}) {
    if (!(v >= 1) || v > 4294967295.0) {
      return fail(std::string(what) + " would be " + std::to_string(v) +
                  " drive units, outside 1..2^32-1: check the joint's following_error_rad, "
                  "max_speed_rad_s, gear_ratio and units");
    }
  }
  // What the drive may lack: a warning names the object and the drive is driven without it.
  // What the safety needs (the host's heartbeat 0x1016, the following error 0x6065/0x6066) and
  // what the mode needs are required.
  enum Need : std::uint8_t { required, optional };
  struct Write {
    ObjectAddress o;
    std::uint32_t value;
    std::size_t bytes;
    const char* what;
    Need need = required;
    const char* without = "";  ///< what it means to go without
  };
  const Write writes[] = {
      {{0x6060, 0}, mode, 1, "modes of operation"},
      {{0x60C2, 1},
       period_value,
       1,
       "interpolation period, value",
       optional,
       "the drive follows the SYNC period"},
      {{0x60C2, 2},
       static_cast<std::uint8_t>(static_cast<std::int8_t>(exponent)),
       1,
       "interpolation period, index",
       optional,
       "the drive follows the SYNC period"},
      {{0x6065, 0}, static_cast<std::uint32_t>(window), 4, "following error window"},
      {{0x6066, 0},
       static_cast<std::uint32_t>(opt_.following_error_timeout_ms),
       2,
       "following error time out"},
      {{0x607D, 1},
       u32_of(lo),
       4,
       "software position limit, min",
       optional,
       "only the host's joint limits hold"},
      {{0x607D, 2},
       u32_of(hi),
       4,
       "software position limit, max",
       optional,
       "only the host's joint limits hold"},
      {{0x607F, 0}, static_cast<std::uint32_t>(vmax), 4, "max profile velocity"},
      {{0x6007, 0},
       static_cast<std::uint16_t>(opt_.abort_connection_option),
       2,
       "abort connection option code",
       optional,
       "on losing the host's heartbeat the drive does its own default"},
      {{0x605A, 0},
       static_cast<std::uint16_t>(opt_.quick_stop_option),
       2,
       "quick stop option code"},
      {{0x1017, 0},
       static_cast<std::uint32_t>(opt_.drive_heartbeat_ms),
       2,
       "producer heartbeat time"},
      {{0x1016, 1}, 0, 4, "consumer heartbeat time (off until activate)"},
  };
  for (const Write& w : writes) {
    Result<> r = sdo_.write_checked(n, w.o, w.value, w.bytes, w.what);
    if (r) continue;
    const std::uint32_t abort = sdo_.last_abort();
    const bool absent = abort == abort_code::no_object || abort == abort_code::no_sub;
    char obj[16];
    std::snprintf(obj, sizeof obj, "0x%04X:%02X", w.o.index, w.o.sub);
    if (absent && w.need == optional) {
      warnings_.push_back(who(i) + ": lacks object " + obj + " (" + w.what +
                          "): driven without it; " + w.without);
      continue;
    }
    if (absent) {
      return fail(who(i) + ": lacks object " + obj + " (" + w.what +
                  "), which the safety or the mode needs: not driven");
    }
    return r;
  }
  auto rated = sdo_.read(n, {0x6076, 0}, 4, "motor rated torque");
  if (rated && *rated == 0 && opt_.mode == Cia402Mode::cst) {
    return fail(who(i) +
                ": object 0x6076 (motor rated torque) is 0: torque mode (cst) commands in per "
                "mille of it, so every torque would be 0; set the drive's rated torque");
  }
  if (rated) {
    rated_nm_[i] = static_cast<double>(*rated) / 1000.0;
  } else if (opt_.mode == Cia402Mode::cst || sdo_.last_abort() == 0) {
    return Error{rated.error()};  // torque mode needs it; a timeout is a timeout
  } else {
    rated_nm_[i] = 0;  // no torque reading in CSP without it
  }
  return configure_pdos(i);
}

Result<> Cia402Backend::configure_pdos(std::size_t i) {
  const std::uint8_t n = opt_.joints[i].node;
  // Disable every PDO first: a drive's defaults are not trusted (CiA 301: bit 31 = invalid).
  for (int k = 1; k <= 4; ++k) {
    const auto ku = static_cast<std::uint16_t>(k - 1);
    for (const auto& [index, id] :
         {std::pair{static_cast<std::uint16_t>(0x1400 + ku), rpdo_id(k, n)},
          std::pair{static_cast<std::uint16_t>(0x1800 + ku), tpdo_id(k, n)}}) {
      Result<> r = sdo_.write(n, {index, 1}, kPdoInvalid | id, 4, "PDO COB-ID (disable)");
      if (!r && !(k > 1 && sdo_.last_abort() == abort_code::no_object)) return r;
    }
  }
  struct Map {
    std::uint16_t comm, map;
    std::uint32_t id;
    std::uint32_t entries[2];
  };
  const bool csp = opt_.mode == Cia402Mode::csp;
  const Map maps[] = {
      {0x1400,
       0x1600,
       rpdo_id(1, n),
       {pdo_map_entry(0x6040, 0, 16),
        csp ? pdo_map_entry(0x607A, 0, 32) : pdo_map_entry(0x6071, 0, 16)}},
      {0x1800, 0x1A00, tpdo_id(1, n), {pdo_map_entry(0x6041, 0, 16), pdo_map_entry(0x6064, 0, 32)}},
      {0x1801, 0x1A01, tpdo_id(2, n), {pdo_map_entry(0x606C, 0, 32), pdo_map_entry(0x6077, 0, 16)}},
  };
  for (const Map& m : maps) {
    const bool rx = m.comm < 0x1800;
    const char* what = rx ? "RPDO mapping" : "TPDO mapping";
    if (Result<> r = sdo_.write_checked(n, {m.map, 0}, 0, 1, what); !r) return r;
    for (std::uint8_t s = 0; s < 2; ++s) {
      if (Result<> r = sdo_.write_checked(n, {m.map, static_cast<std::uint8_t>(s + 1)},
                                          m.entries[s], 4, what);
          !r) {
        return r;
      }
    }
    if (Result<> r = sdo_.write_checked(n, {m.map, 0}, 2, 1, what); !r) return r;
    if (Result<> r =
            sdo_.write_checked(n, {m.comm, 2}, 1, 1, "PDO transmission type (synchronous)");
        !r) {
      return r;
    }
    if (Result<> r = sdo_.write_checked(n, {m.comm, 1}, m.id, 4, "PDO COB-ID (enable)"); !r) {
      return r;
    }
  }
  return ok();
}

Result<> Cia402Backend::walk(DriveGoal goal, std::uint32_t joints, std::uint32_t& reached_mask) {
  const std::int64_t deadline = clock_.now_ns() + opt_.state_timeout_ns;
  const auto period_ns = static_cast<std::int64_t>(std::llround(opt_.period_s * 1e9));
  reached_mask = 0;
  const bool enabling = goal == DriveGoal::operation_enabled;
  // A drive in Fault on the way up: reset only where the set-up says so, once, and given up
  // on when it faults again or is still in Fault kResetWindowNs after the reset.
  constexpr std::int64_t kResetWindowNs = 100'000'000;
  std::array<bool, kMaxJoints> was_fault{};
  std::array<int, kMaxJoints> episodes{};
  std::array<std::int64_t, kMaxJoints> reset_at{};  // when its one reset went out; 0: none
  while (true) {
    cycle(true);
    bool all = true;
    for (std::size_t i = 0; i < n_; ++i) {
      if ((joints & (1u << i)) == 0) continue;
      if (!got1_[i]) {
        all = false;
        continue;
      }
      const DriveState s = decode_statusword(health_[i].statusword);
      if (enabling && s == DriveState::fault) {
        const std::int64_t now = clock_.now_ns();
        if (!was_fault[i]) ++episodes[i];
        was_fault[i] = true;
        const char* why = nullptr;
        if (opt_.fault_reset == FaultReset::never) {
          why =
              "not reset (backend.fault_reset: never); clear the cause and reset it at the "
              "drive, or set backend.fault_reset: on_activate";
        } else if (episodes[i] >= 2) {
          why =
              "it faulted again after its fault reset: not reset again; clear the cause at "
              "the drive";
        } else if (reset_at[i] > 0 && now - reset_at[i] > kResetWindowNs) {
          why =
              "still in Fault 100 ms after its fault reset: not reset again; clear the cause "
              "at the drive";
        }
        if (why != nullptr) {
          const std::uint16_t code = error_code(i);
          const std::string code_text = code != 0 ? "error code 0x603F: " + emcy_text(code)
                                                  : std::string("no error code in 0x603F");
          return fail(name_ + ": " + who(i) + " is in Fault (" + code_text + "): " + why);
        }
        if (reset_at[i] == 0) reset_at[i] = std::max<std::int64_t>(now, 1);
      }
      if (s != DriveState::fault) was_fault[i] = false;
      if (reached(s, goal)) {
        reached_mask |= 1u << i;
      } else {
        reached_mask &= ~(1u << i);
        all = false;
      }
      // Seed the target with where the drive is, so enabling does not jump.
      target_[i] = pos_[i];
      torque_[i] = 0;
      encode_rpdo(i, reached(s, goal) ? cw_[i] : next_controlword(s, goal, cw_[i]));
    }
    if (all) return ok();
    if (clock_.now_ns() >= deadline) break;
    wait_ns(period_ns);
  }
  std::string missing;
  for (std::size_t i = 0; i < n_; ++i) {
    if ((joints & (1u << i)) == 0 || (reached_mask & (1u << i)) != 0) continue;
    if (!missing.empty()) missing += ", ";
    missing += who(i) + (got1_[i] ? std::string(" in ") + to_string(drive_state(i))
                                  : std::string(" silent"));
  }
  return fail(name_ + ": not in " +
              (goal == DriveGoal::operation_enabled ? "Operation enabled" : "Switch on disabled") +
              " within " + std::to_string(opt_.state_timeout_ns / 1'000'000) + " ms: " + missing);
}

std::uint16_t Cia402Backend::error_code(std::size_t i) {
  auto v = sdo_.read(opt_.joints[i].node, {0x603F, 0}, 2, "error code");
  return v ? static_cast<std::uint16_t>(*v) : 0;
}

Result<> Cia402Backend::activate() {
  if (!configured_) return fail(name_ + ": activate() before configure()");
  fault_ = Cia402Fault::none;
  fault_joint_ = -1;
  active_ = false;
  have_state_ = {};
  for (auto& h : health_) h.consecutive_missed = 0;
  // The drives watch the host from now on: a host that dies leaves them to stop themselves.
  for (std::size_t i = 0; i < n_; ++i) {
    const std::uint32_t consumer = static_cast<std::uint32_t>(opt_.host_node) << 16 |
                                   static_cast<std::uint32_t>(opt_.heartbeat_timeout_ms);
    if (Result<> r = sdo_.write_checked(opt_.joints[i].node, {0x1016, 1}, consumer, 4,
                                        "consumer heartbeat time (the host)");
        !r) {
      return with_context(name_ + ": " + who(i) + ": ", r);
    }
  }
  next_heartbeat_ns_ = 0;
  heartbeat_if_due(clock_.now_ns());
  for (std::size_t i = 0; i < n_; ++i) {
    (void)tx_.send(nmt_frame(NmtCommand::start, opt_.joints[i].node));
    heartbeat_ns_[i] = clock_.now_ns();
    encode_rpdo(i, controlword::disable_voltage);
  }
  std::uint32_t reached_mask = 0;
  const std::uint32_t all = n_ >= 32 ? ~0u : (1u << n_) - 1;
  Result<> r = walk(DriveGoal::operation_enabled, all, reached_mask);
  if (!r) return r;
  if (fault_ != Cia402Fault::none) return fail(describe_fault());
  active_ = true;
  load_ = can::BusLoadMeter(opt_.bitrate_bit_s, opt_.period_s);  // the cyclic load from here
  return ok();
}

Result<> Cia402Backend::deactivate() {
  if (!configured_) return ok();
  active_ = false;
  // Only drives that still answer can be walked; the others are named below.
  std::uint32_t answering = 0;
  for (std::size_t i = 0; i < n_; ++i) {
    if (health_[i].consecutive_missed < opt_.silent_cycles) answering |= 1u << i;
    target_[i] = pos_[i];
    torque_[i] = 0;
    encode_rpdo(i, cw_[i] == 0 ? controlword::disable_voltage : controlword::switch_on);
  }
  std::uint32_t off = 0;
  Result<> walked = walk(DriveGoal::switch_on_disabled, answering, off);
  std::string unconfirmed;
  for (std::size_t i = 0; i < n_; ++i) {
    const std::uint8_t node = opt_.joints[i].node;
    if ((off & (1u << i)) != 0) {
      // Off and confirmed: stop watching the host, back to pre-operational.
      (void)sdo_.write(node, {0x1016, 1}, 0, 4, "consumer heartbeat time (off)");
      (void)tx_.send(nmt_frame(NmtCommand::enter_pre_operational, node));
      continue;
    }
    if (!unconfirmed.empty()) unconfirmed += ", ";
    unconfirmed += who(i);
  }
  if (unconfirmed.empty()) return ok();
  char guard[160];
  std::snprintf(guard, sizeof guard,
                "; each guards itself: without the host's heartbeat for %d ms it runs 0x6007 = %d "
                "(3 = quick stop, then power off)",
                opt_.heartbeat_timeout_ms, opt_.abort_connection_option);
  return fail(name_ + ": not confirmed in Switch on disabled: " + unconfirmed + guard +
              (walked ? "" : " [" + walked.error() + "]"));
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
