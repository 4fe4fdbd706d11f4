// The CiA 402 backend's activate() and deactivate(): the drives walked through the CiA 402
// state machine together, to operation enabled and back to switched on (cia402_backend.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>

#include "sketchbot/hal/canopen/cia402_backend.hpp"

namespace sketchbot::hal::canopen {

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

}  // namespace sketchbot::hal::canopen
