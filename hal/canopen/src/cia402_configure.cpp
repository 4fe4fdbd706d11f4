// The CiA 402 backend's configure(): each drive booted, checked and set up by SDO (mode,
// interpolation period, heartbeats, limits), and its PDOs mapped (cia402_backend.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sketchbot/hal/canopen/cia402_backend.hpp"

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

std::uint32_t u32_of(std::int64_t v) noexcept {
  return static_cast<std::uint32_t>(static_cast<std::uint64_t>(v));
}

std::string hex4(std::uint32_t v) {
  char b[16];
  std::snprintf(b, sizeof b, "0x%04X", v);
  return b;
}

}  // namespace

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
  const Map offsets = {
      0x1401, 0x1601, rpdo_id(2, n), {pdo_map_entry(0x60B1, 0, 32), pdo_map_entry(0x60B2, 0, 16)}};
  for (const Map& m : maps) {
    if (Result<> r = map_pdo(n, m.comm, m.map, m.id, m.entries); !r) return r;
  }
  if (opt_.offsets) return map_pdo(n, offsets.comm, offsets.map, offsets.id, offsets.entries);
  return ok();
}

// One PDO: its mapping emptied, the two entries written, their count, synchronous, enabled;
// every value read back.
Result<> Cia402Backend::map_pdo(std::uint8_t n, std::uint16_t comm, std::uint16_t map,
                                std::uint32_t id, const std::uint32_t (&entries)[2]) {
  const char* what = comm < 0x1800 ? "RPDO mapping" : "TPDO mapping";
  if (Result<> r = sdo_.write_checked(n, {map, 0}, 0, 1, what); !r) return r;
  for (std::uint8_t s = 0; s < 2; ++s) {
    if (Result<> r =
            sdo_.write_checked(n, {map, static_cast<std::uint8_t>(s + 1)}, entries[s], 4, what);
        !r) {
      return r;
    }
  }
  if (Result<> r = sdo_.write_checked(n, {map, 0}, 2, 1, what); !r) return r;
  if (Result<> r = sdo_.write_checked(n, {comm, 2}, 1, 1, "PDO transmission type (synchronous)");
      !r) {
    return r;
  }
  return sdo_.write_checked(n, {comm, 1}, id, 4, "PDO COB-ID (enable)");
}

}  // namespace sketchbot::hal::canopen
