// The loop on the real clock: overruns stay on the grid, skip the missed slots, and the leaky
// bucket turns repeated overruns into a controlled stop.
#include <CppUTest/TestHarness.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "rt/rt_fixtures.hpp"
#include "sketchbot/hal/make_backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"

using namespace sketchbot;
using namespace sketchbot::rt;

namespace {

// Passes everything through; cycles first..last take `extra_ms` longer in write().
class SlowBackend final : public hal::Backend {
 public:
  SlowBackend(hal::Backend& inner, int first, int last, int extra_ms)
      : inner_(inner), first_(first), last_(last), extra_ms_(extra_ms) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "slow"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return inner_.joint_count(); }
  [[nodiscard]] hal::CommandInterface command_interface() const noexcept override {
    return inner_.command_interface();
  }
  [[nodiscard]] bool owns_clock() const noexcept override { return false; }
  hal::StepResult configure() override { return hal::StepResult::success(); }
  hal::StepResult activate() override { return hal::StepResult::success(); }
  hal::Status read(hal::JointState& s) noexcept override { return inner_.read(s); }
  hal::Status write(const hal::JointCommand& c) noexcept override {
    if (cycle_ >= first_ && cycle_ <= last_) {
      std::this_thread::sleep_for(std::chrono::milliseconds(extra_ms_));
    }
    ++cycle_;
    return inner_.write(c);
  }
  hal::StepResult deactivate() override { return inner_.deactivate(); }
  void close() noexcept override {}

 private:
  hal::Backend& inner_;
  int first_, last_, extra_ms_;
  int cycle_ = 0;
};

}  // namespace

TEST_GROUP(Loop){};

TEST(Loop, OverrunsSkipSlotsAndEscalateToAControlledStop) {
  config::RobotConfig cfg = test::loopback_config();
  std::string error;
  const PathGeometry g = *path_geometry(cfg, error);
  const TimedPath path = *TimedPath::build(test::squares(1), cfg.motion, g, error);
  hal::MonotonicClock clock;  // the simulator runs on the real clock too
  auto inner = hal::make_backend(cfg, clock, error);
  CHECK(inner->configure().ok && inner->activate().ok);
  SlowBackend slow(*inner, 5, 20, 25);  // 25 ms extra: each of these cycles misses 2 slots
  hal::JointState s;
  slow.read(s);
  cfg.safety.stop_lift_s = 0.05;
  cfg.safety.stop_hold_s = 0.05;
  Controller ctl(cfg, g, path, slow.command_interface());
  CHECK(ctl.start(s).ok);
  LoopTiming timing;
  std::atomic<bool> stop{false};
  LoopOptions o;
  o.real_clock = true;
  o.overrun_fault_after = 3;
  o.overrun_window_cycles = 100;
  const LoopResult r = run_loop(o, slow, ctl, timing, nullptr, stop);
  inner->deactivate();
  CHECK(ctl.reason() == StopReason::overrun);
  LONGS_EQUAL(9, exit_code(ctl.reason()));
  // Three overruns fill the bucket; the fourth cycle's check stops the controller, whose
  // controlled stop then runs through the remaining slow cycles.
  CHECK(timing.overruns >= 3);
  // Each slow cycle took ~35 ms of a 10 ms grid: the next 2 or 3 deadlines were skipped.
  CHECK(timing.missed_slots >= 2 * timing.overruns);
  CHECK(timing.missed_slots <= 10 * timing.overruns);  // a loaded machine adds some
  CHECK(r.cycles < 100);
}
