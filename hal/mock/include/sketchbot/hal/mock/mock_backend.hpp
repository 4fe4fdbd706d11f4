// The `mock` backend: ideal actuators that are where they were last commanded, with explicit,
// scheduled faults. For tests of the loop and the supervisor, and for timing runs that leave
// the backend out (sketch-jitter --no-backend).
//
// Each read() returns the last command's position and velocity (the initial positions before
// the first write). Cycles count read() calls from 0 after activate(). Settings (MockOptions,
// or `backend: {type: mock, mock: {...}}` in a config):
//   write_delay_ns   write() takes this much longer (sleeps on the clock) in the delay window
//   drop_*           replies lost: read() keeps the old state and says degraded
//   *_fault_at_cycle read()/write() say fault from that cycle on
//   fail_activate / fail_deactivate   the lifecycle step fails with a message
// Pacing: `hardware` makes read() wait for the mock's own tick (tick_ns, each tick moved by a
// deterministic pseudo-random jitter of up to ± tick_jitter_ns), as DCM and LoLA do; ticks
// that passed while the caller was late are skipped, not delivered at once. On a virtual clock
// the wait moves the clock. Otherwise lockstep on a virtual clock, sleep on a
// real one. read()/write() are real-time safe.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/core/window.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::mock {

struct MockOptions {
  std::vector<std::string> joint_names;  ///< one per joint (1..kMaxJoints)
  std::array<double, kMaxJoints> initial_position_rad{};
  CommandInterface interface = CommandInterface::effort;
  bool hardware_pacing = false;
  std::int64_t tick_ns = 10'000'000;
  std::int64_t tick_jitter_ns = 0;
  std::int64_t write_delay_ns = 0;
  Window delay_window{0, 0};  ///< cycles whose write() takes write_delay_ns longer
  Window drop_window{-1, 1};  ///< cycles whose reply is lost (read() degraded, state kept)
  std::uint64_t drop_every = 0;
  std::int64_t read_fault_at_cycle = -1;
  std::int64_t write_fault_at_cycle = -1;
  bool fail_activate = false;
  bool fail_deactivate = false;
};

class MockBackend final : public Backend {
 public:
  /// `clock` must outlive the backend; hardware pacing and the write delay wait on it.
  MockBackend(MockOptions options, Clock& clock);

  [[nodiscard]] std::string_view name() const noexcept override { return "mock"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override {
    return opt_.joint_names.size();
  }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return opt_.interface;
  }
  [[nodiscard]] Pacing pacing() const noexcept override;

  Result<> configure() override;
  Result<> activate() override;
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override;
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override;
  Result<> deactivate() override;
  void close() noexcept override {}
  [[nodiscard]] BackendReport report() const override;

  [[nodiscard]] std::uint64_t dropped() const noexcept { return dropped_; }
  [[nodiscard]] bool active() const noexcept { return active_; }

 private:
  [[nodiscard]] bool dropped_at(std::uint64_t cycle) const noexcept;
  [[nodiscard]] std::int64_t jitter() noexcept;

  MockOptions opt_;
  Clock& clock_;
  std::array<double, kMaxJoints> position_{};
  std::array<double, kMaxJoints> velocity_{};
  JointCommand last_{};
  std::uint64_t reads_ = 0, writes_ = 0, dropped_ = 0;
  std::int64_t next_tick_ns_ = 0;
  std::uint64_t rng_ = 0x9E3779B97F4A7C15ull;
  bool configured_ = false, active_ = false;
  const char* fault_ = nullptr;  ///< the first fault, for report()
};

}  // namespace sketchbot::hal::mock
