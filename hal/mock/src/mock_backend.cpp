#include "sketchbot/hal/mock/mock_backend.hpp"

namespace sketchbot::hal::mock {

MockBackend::MockBackend(MockOptions options, Clock& clock)
    : opt_(std::move(options)), clock_(clock) {}

Pacing MockBackend::pacing() const noexcept {
  if (opt_.hardware_pacing) return Pacing::hardware;
  return clock_.is_virtual() ? Pacing::lockstep : Pacing::sleep;
}

Result<> MockBackend::configure() {
  const std::size_t n = opt_.joint_names.size();
  if (n == 0 || n > kMaxJoints) {
    return fail("mock: expected 1 to " + std::to_string(kMaxJoints) + " joints, got " +
                std::to_string(n));
  }
  if (opt_.hardware_pacing &&
      (opt_.tick_ns <= 0 || opt_.tick_jitter_ns < 0 || 2 * opt_.tick_jitter_ns >= opt_.tick_ns)) {
    return fail("mock: the tick must be > 0 and its jitter below half of it");
  }
  position_ = opt_.initial_position_rad;
  velocity_ = {};
  configured_ = true;
  return ok();
}

Result<> MockBackend::activate() {
  if (!configured_) return fail("mock: activate() before configure()");
  if (opt_.fail_activate) return fail("mock: activate() fails (fail_activate is set)");
  reads_ = writes_ = dropped_ = 0;
  fault_ = nullptr;
  next_tick_ns_ = clock_.now_ns();
  active_ = true;
  return ok();
}

Result<> MockBackend::deactivate() {
  if (!active_) return ok();
  active_ = false;
  if (opt_.fail_deactivate) return fail("mock: deactivate() fails (fail_deactivate is set)");
  return ok();
}

std::int64_t MockBackend::jitter() noexcept {
  if (opt_.tick_jitter_ns == 0) return 0;
  // xorshift64: deterministic, allocation-free.
  rng_ ^= rng_ << 13;
  rng_ ^= rng_ >> 7;
  rng_ ^= rng_ << 17;
  const auto span = static_cast<std::uint64_t>(2 * opt_.tick_jitter_ns + 1);
  return static_cast<std::int64_t>(rng_ % span) - opt_.tick_jitter_ns;
}

bool MockBackend::dropped_at(std::uint64_t cycle) const noexcept {
  if (opt_.drop_window.contains(static_cast<std::int64_t>(cycle))) {
    return true;
  }
  return opt_.drop_every > 0 && cycle % opt_.drop_every == opt_.drop_every - 1;
}

Status MockBackend::read(JointState& state) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  const std::uint64_t cycle = reads_++;
  if (opt_.hardware_pacing) {
    // The device's tick: its own grid, plus jitter. Ticks that passed while the caller was
    // late are gone (the device does not wait): the next one after now comes.
    next_tick_ns_ += opt_.tick_ns;
    const std::int64_t now = clock_.now_ns();
    if (next_tick_ns_ < now) {
      next_tick_ns_ += (now - next_tick_ns_ + opt_.tick_ns - 1) / opt_.tick_ns * opt_.tick_ns;
    }
    SKETCHBOT_RT_BLOCKING_OK("the simulated device's tick: the backend's own wait");
    clock_.sleep_until_ns(next_tick_ns_ + jitter());
  }
  if (opt_.read_fault_at_cycle >= 0 &&
      cycle >= static_cast<std::uint64_t>(opt_.read_fault_at_cycle)) {
    if (fault_ == nullptr) fault_ = "read fault injected (read_fault_at_cycle)";
    return Status::fault;
  }
  const std::size_t n = opt_.joint_names.size();
  for (std::size_t i = 0; i < n; ++i) {
    state.position_rad[i] = position_[i];
    state.velocity_rad_s[i] = velocity_[i];
  }
  if (dropped_at(cycle)) {
    ++dropped_;  // the state of the last reply stands
    return Status::degraded;
  }
  for (std::size_t i = 0; i < n; ++i) state.effort_nm[i] = last_.effort_nm[i];
  state.stamp_ns = static_cast<std::uint64_t>(clock_.now_ns());
  return Status::ok;
}

Status MockBackend::write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_) return Status::fault;
  const std::uint64_t cycle = writes_++;
  if (opt_.write_delay_ns > 0 && opt_.delay_window.contains(static_cast<std::int64_t>(cycle))) {
    SKETCHBOT_RT_BLOCKING_OK("the simulated slow device I/O (write_delay_ns)");
    clock_.sleep_until_ns(clock_.now_ns() + opt_.write_delay_ns);
  }
  if (opt_.write_fault_at_cycle >= 0 &&
      cycle >= static_cast<std::uint64_t>(opt_.write_fault_at_cycle)) {
    if (fault_ == nullptr) fault_ = "write fault injected (write_fault_at_cycle)";
    return Status::fault;
  }
  last_ = command;
  // Ideal actuators: at the commanded position (the reference; position backends add the
  // PID's correction to it), moving at the commanded rate.
  for (std::size_t i = 0; i < opt_.joint_names.size(); ++i) {
    position_[i] = command.position_rad[i];
    velocity_[i] = command.velocity_rad_s[i];
  }
  return Status::ok;
}

BackendReport MockBackend::report() const {
  BackendReport r;
  if (fault_ != nullptr) r.fault = std::string("mock: ") + fault_;
  r.counters = {{"reads", static_cast<double>(reads_)},
                {"writes", static_cast<double>(writes_)},
                {"dropped_replies", static_cast<double>(dropped_)},
                // The mock's own side: still energised (activated and not deactivated)?
                {"mock.energised", active_ ? 1.0 : 0.0}};
  return r;
}

}  // namespace sketchbot::hal::mock
