// The loop with each pacing, on the mock backend: on the real clock overruns stay on the grid,
// skip the missed slots, and the leaky bucket turns repeated overruns into a controlled stop; a
// failed write stops at once; a hardware-paced backend gives the controller the measured dt of
// each tick; a pacing that does not fit the clock is refused before anything runs.
#include <CppUTest/TestHarness.h>

#include <pthread.h>
#include <sched.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <thread>
#include <vector>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/log_writer.hpp"
#include "sketchbot/rt/loop.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using namespace sketchbot::rt;

namespace {

struct MockRig {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  PathGeometry g = *path_geometry(cfg);
  TimedPath path = *TimedPath::build(test::squares(1), cfg.motion, g);
  ControllerModel model;
  std::unique_ptr<hal::mock::MockBackend> backend;
  std::unique_ptr<Controller> ctl;
  core::SpscRing<LogRecord> ring{1 << 15};
  LoopTiming timing;
  std::atomic<bool> stop{false};
  std::vector<LogRecord> records;

  // Builds the mock on `clock`, activates it and starts the controller.
  void start(hal::mock::MockOptions mo, hal::Clock& clock) {
    model = test::controller_model(cfg);
    backend = std::make_unique<hal::mock::MockBackend>(std::move(mo), clock);
    if (!backend->configure() || !backend->activate()) FAIL("mock start-up");
    hal::JointState s;
    CHECK(backend->read(s) == hal::Status::ok);
    ctl = std::make_unique<Controller>(model, g, path, backend->command_interface());
    CHECK(ctl->start(s).ok());
  }
  LoopResult run(hal::Clock& clock, LoopOptions o = {}) {
    const LoopResult r = run_loop(o, *backend, clock, *ctl, timing, &ring, stop);
    LogRecord rec;
    while (ring.pop(rec)) records.push_back(rec);
    CHECK(backend->deactivate().ok());
    return r;
  }
};

}  // namespace

TEST_GROUP(Loop){};

TEST(Loop, OverrunsSkipSlotsAndEscalateToAControlledStop) {
  MockRig rig;
  rig.cfg.safety.stop_lift_s = 0.05;
  rig.cfg.safety.stop_hold_s = 0.05;
  hal::MonotonicClock clock;
  hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
  mo.write_delay_ns = 25'000'000;  // 25 ms extra: each of these cycles misses 2 slots
  mo.delay_window.from = 5;
  mo.delay_window.count = 16;
  rig.start(mo, clock);
  CHECK(rig.backend->pacing() == hal::Pacing::sleep);
  LoopOptions o;
  o.overrun_fault_after = 3;
  o.overrun_window_cycles = 100;
  const LoopResult r = rig.run(clock, o);
  CHECK(rig.ctl->reason() == StopReason::overrun);
  LONGS_EQUAL(9, exit_code(rig.ctl->reason()));
  // Three overruns fill the bucket; the fourth cycle's check stops the controller, whose
  // controlled stop then runs through the remaining slow cycles.
  CHECK(rig.timing.overruns >= 3);
  // Each slow cycle took ~35 ms of a 10 ms grid: the next 2 or 3 deadlines were skipped.
  CHECK(rig.timing.missed_slots >= 2 * rig.timing.overruns);
  CHECK(rig.timing.missed_slots <= 10 * rig.timing.overruns);  // a loaded machine adds some
  CHECK(r.cycles < 100);
  CHECK(rig.timing.wake_latency.count() == r.cycles);
}

TEST(Loop, AFailedWriteStopsTheControllerOnTheNextCycle) {
  MockRig rig;
  hal::VirtualClock clock;
  hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
  mo.write_fault_at_cycle = 50;
  rig.start(mo, clock);
  const LoopResult r = rig.run(clock);
  CHECK(rig.ctl->reason() == StopReason::backend_fault);
  // Write 50 failed; step 51 saw it and finished (limp), and that was the last cycle.
  LONGS_EQUAL(52, r.cycles);
  CHECK(r.write_faults >= 1);
  CHECK(rig.records.back().status == motion::LinkStatus::fault);
  CHECK(rig.ctl->phase() == Phase::finished);
  STRCMP_EQUAL("mock: write fault injected (write_fault_at_cycle)",
               rig.backend->report().fault.c_str());
}

TEST(Loop, HardwarePacingGivesTheControllerTheMeasuredTick) {
  MockRig rig;
  hal::VirtualClock clock;
  hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
  mo.hardware_pacing = true;
  mo.tick_ns = 12'000'000;  // LoLA's 12 ms, on a loop configured for 10 ms
  mo.tick_jitter_ns = 1'000'000;
  rig.start(mo, clock);
  CHECK(rig.backend->pacing() == hal::Pacing::hardware);
  const std::int64_t t0 = clock.now_ns();
  const LoopResult r = rig.run(clock);
  CHECK(r.refused == nullptr);
  CHECK(rig.ctl->reason() == StopReason::done);
  CHECK(rig.timing.pacing == hal::Pacing::hardware);
  LONGS_EQUAL(r.cycles - 1, rig.timing.tick_interval.count());
  DOUBLES_EQUAL(12'000.0, rig.timing.tick_interval.avg_ns() / 1000.0, 200.0);
  // Two ticks each ±1 ms off the 12 ms grid: 10 to 14 ms apart.
  CHECK(rig.timing.tick_interval.min_ns() >= 10'000'000);
  CHECK(rig.timing.tick_interval.max_ns() <= 14'000'000);
  CHECK(rig.timing.tick_interval.max_ns() > rig.timing.tick_interval.min_ns());  // it jitters
  // The controller's time is the device's: each step's t is the previous one plus the
  // measured interval, and the last one is where the device's clock stands.
  bool varied = false;
  for (std::size_t i = 2; i < rig.records.size(); ++i) {
    const double dt = rig.records[i].t_s - rig.records[i - 1].t_s;
    CHECK(dt > 0.0099 && dt < 0.0141);
    if (std::abs(dt - 0.012) > 1e-4) varied = true;
  }
  CHECK(varied);
  const double device_s = static_cast<double>(clock.now_ns() - t0) * 1e-9;
  // The first step is at t = 0 after the start-up read's tick, the last one a tick before now.
  DOUBLES_EQUAL(device_s, rig.records.back().t_s + 0.012, 0.003);
  // The controller's time ends one measured tick after the last step: that tick is 10 to 14 ms
  // long (each tick ±1 ms off the grid), so within 2 ms of the mean interval.
  DOUBLES_EQUAL(rig.records.back().t_s + rig.timing.tick_interval.avg_ns() * 1e-9,
                r.controller_time_s, 0.0021);
  // The drawing took the plan's time, counted in measured ticks, not in 10 ms cycles.
  CHECK(static_cast<double>(r.cycles) * 0.012 < rig.ctl->total_time_s() + 0.5);
  LONGS_EQUAL(0, rig.timing.overruns);
}

TEST(Loop, ALateHardwareTickIsAnOverrun) {
  MockRig rig;
  hal::VirtualClock clock;
  hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
  mo.hardware_pacing = true;
  mo.tick_ns = 10'000'000;
  mo.write_delay_ns = 25'000'000;  // on a virtual clock the delay moves time: ticks are missed
  mo.delay_window.from = 100;
  mo.delay_window.count = 1;
  rig.start(mo, clock);
  const LoopResult r = rig.run(clock);
  CHECK(rig.ctl->reason() == StopReason::done);
  LONGS_EQUAL(1, rig.timing.overruns);
  CHECK(rig.timing.missed_slots >= 2);
  CHECK(r.cycles > 100);
}

TEST(Loop, DroppedRepliesAreToleratedUpToTheFeedbackTimeout) {
  {
    MockRig rig;
    hal::VirtualClock clock;
    hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
    mo.drop_window.from = 100;
    mo.drop_window.count = rig.cfg.safety.feedback_timeout_cycles - 1;
    rig.start(mo, clock);
    rig.run(clock);
    CHECK(rig.ctl->reason() == StopReason::done);
    CHECK(rig.backend->dropped() == static_cast<std::uint64_t>(mo.drop_window.count));
  }
  {
    MockRig rig;
    hal::VirtualClock clock;
    hal::mock::MockOptions mo = hal::mock::mock_options(rig.cfg);
    mo.drop_window.from = 100;
    mo.drop_window.count = rig.cfg.safety.feedback_timeout_cycles;
    rig.start(mo, clock);
    const LoopResult r = rig.run(clock);
    CHECK(rig.ctl->reason() == StopReason::feedback_timeout);
    // Read 0 was the start-up read: the drop window starts at the loop's 100th cycle.
    LONGS_EQUAL(100 + mo.drop_window.count - 1, r.cycles);
  }
}

TEST(Loop, APacingThatDoesNotFitTheClockIsRefused) {
  MockRig rig;
  hal::MonotonicClock real;
  hal::VirtualClock virt;
  rig.start(hal::mock::mock_options(rig.cfg), real);  // sleep pacing
  CHECK(rig.backend->pacing() == hal::Pacing::sleep);
  LoopResult r = run_loop({}, *rig.backend, virt, *rig.ctl, rig.timing, nullptr, rig.stop);
  CHECK(r.refused != nullptr);
  LONGS_EQUAL(0, r.cycles);
  MockRig lockstep;
  lockstep.start(hal::mock::mock_options(lockstep.cfg), virt);
  r = run_loop({}, *lockstep.backend, real, *lockstep.ctl, lockstep.timing, nullptr, lockstep.stop);
  STRCMP_EQUAL(sketchbot::hal::clock_misfit(sketchbot::hal::Pacing::lockstep, false), r.refused);
  STRCMP_CONTAINS("needs the virtual clock", r.refused);
  LONGS_EQUAL(0, lockstep.timing.cycles);
  CHECK(rig.backend->deactivate().ok() && lockstep.backend->deactivate().ok());
}

TEST(Loop, OnTheVirtualClockAFullRingWaitsForTheWriterAndLosesNothing) {
  // A 16-record ring and a slow writer: every cycle reaches it, in order.
  MockRig rig;
  hal::VirtualClock clock;
  rig.start(hal::mock::mock_options(rig.cfg), clock);
  core::SpscRing<LogRecord> ring(16);
  std::atomic<bool> done{false};
  std::vector<std::uint64_t> cycles;
  std::thread writer([&] {
    LogRecord rec;
    for (int n = 0;;) {
      // `done` read before the pop: once it is set every record is in the ring, so an empty
      // ring then means the end. (Read after a failed pop, it lost the records pushed between
      // the two on a loaded machine: 1400 of 1402.)
      const bool finished = done.load();
      if (ring.pop(rec)) {
        cycles.push_back(rec.cycle);
        if (++n % 8 == 0) std::this_thread::sleep_for(std::chrono::microseconds(200));
      } else if (finished) {
        break;
      }
    }
  });
  const LoopResult r = run_loop({}, *rig.backend, clock, *rig.ctl, rig.timing, &ring, rig.stop);
  done = true;
  writer.join();
  CHECK(rig.ctl->reason() == StopReason::done);
  LONGS_EQUAL(0, r.log_dropped);
  LONGS_EQUAL(r.cycles, cycles.size());
  for (std::size_t i = 0; i < cycles.size(); ++i) LONGS_EQUAL(i, cycles[i]);
}

TEST(Loop, OnTheRealClockAFullRingDropsAndCountsButNeverWaits) {
  // Nobody drains the 16-record ring: the loop keeps its grid and counts every lost record.
  MockRig rig;
  rig.cfg.safety.stop_lift_s = 0.02;
  rig.cfg.safety.stop_hold_s = 0.02;
  hal::MonotonicClock clock;
  rig.start(hal::mock::mock_options(rig.cfg), clock);
  core::SpscRing<LogRecord> ring(16);
  LoopOptions o;
  o.period_ns = 2'000'000;
  o.max_cycles = 100;
  o.overrun_fault_after = 1000000;  // a loaded machine must not end this run early
  o.overrun_window_cycles = 1000000;
  const std::int64_t t0 = hal::monotonic_ns();
  const LoopResult r = run_loop(o, *rig.backend, clock, *rig.ctl, rig.timing, &ring, rig.stop);
  const std::int64_t wall = hal::monotonic_ns() - t0;
  CHECK(r.cycles > 100);
  // Waiting for a writer (as the virtual clock does) would have taken 5 s at the first full
  // ring; the run took its cycles' time.
  CHECK_TEXT(wall < 3'000'000'000, std::to_string(wall).c_str());
  LONGS_EQUAL(r.cycles - 16, r.log_dropped);
  LogRecord rec;
  for (std::uint64_t i = 0; i < 16; ++i) {
    CHECK(ring.pop(rec));
    LONGS_EQUAL(i, rec.cycle);  // the first 16 made it; the rest were dropped, not waited for
  }
}

TEST(Loop, TheLogWriterRunsWithNormalSchedulingOffTheLoopsCpu) {
  // This thread plays the loop: SCHED_FIFO 10 (when the machine allows it), pinned to CPU 0.
  // The writer it starts must not inherit either.
  sched_param fifo{};
  fifo.sched_priority = 10;
  const bool rt = pthread_setschedparam(pthread_self(), SCHED_FIFO, &fifo) == 0;
  cpu_set_t one;
  CPU_ZERO(&one);
  CPU_SET(0, &one);
  cpu_set_t before;
  pthread_getaffinity_np(pthread_self(), sizeof before, &before);
  CHECK(pthread_setaffinity_np(pthread_self(), sizeof one, &one) == 0);
  core::SpscRing<LogRecord> ring(16);
  LogWriter writer(ring, {"A"});
  CHECK(writer.open("", false, 1, 1.0, 0).ok());
  int policy = -1;
  cpu_set_t cpus;
  CHECK(writer.thread_scheduling(policy, cpus));
  writer.close();
  sched_param normal{};
  pthread_setschedparam(pthread_self(), SCHED_OTHER, &normal);
  pthread_setaffinity_np(pthread_self(), sizeof before, &before);
  LONGS_EQUAL(SCHED_OTHER, policy);
  if (sysconf(_SC_NPROCESSORS_ONLN) > 1) {
    CHECK_FALSE(CPU_ISSET(0, &cpus));
    LONGS_EQUAL(sysconf(_SC_NPROCESSORS_ONLN) - 1, CPU_COUNT(&cpus));
    STRCMP_CONTAINS("SCHED_OTHER on CPUs 1", writer.placement().c_str());
  }
  if (!rt) UT_PRINT("SCHED_FIFO not permitted here: only the CPU placement was tested");
}
