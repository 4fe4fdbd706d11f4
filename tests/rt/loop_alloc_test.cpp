// The loop body — backend read, controller step (path sample, 3 IK, PID, supervisor), backend
// write, stats, log push — never touches the heap over more than 10,000 cycles.
#include <CppUTest/TestHarness.h>

#include <atomic>

#include "rt/rt_fixtures.hpp"
#include "sketchbot/hal/make_backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"
#include "support/alloc_counter.hpp"

using namespace sketchbot;
using namespace sketchbot::rt;

TEST_GROUP(LoopAllocations){};

TEST(LoopAllocations, PositiveControlTheCounterCounts) {
  test::AllocationCounter counter;
  test::allocate_for_control(16);
  CHECK(counter.count() >= 1);
}

TEST(LoopAllocations, TenThousandCyclesAllocateNothing) {
  config::RobotConfig cfg = test::loopback_config();
  std::string error;
  const PathGeometry g = *path_geometry(cfg, error);
  const Plan plan = test::squares(24);  // about 11,000 cycles
  const TimedPath path = *TimedPath::build(plan, cfg.motion, g, error);
  hal::VirtualClock clock;
  auto backend = hal::make_backend(cfg, clock, error);
  CHECK(backend->configure().ok && backend->activate().ok);
  hal::JointState s;
  backend->read(s);
  Controller ctl(cfg, g, path, backend->command_interface());
  CHECK(ctl.start(s).ok);
  hal::SpscRing<LogRecord> ring(1 << 15);
  LoopTiming timing;
  std::atomic<bool> stop{false};
  LoopOptions o;
  o.real_clock = false;
  o.virtual_clock = &clock;
  LoopResult r;
  {
    test::AllocationCounter counter;
    r = run_loop(o, *backend, ctl, timing, &ring, stop);
    LONGS_EQUAL(0, counter.count());
  }
  CHECK(r.cycles >= 10000);
  CHECK(ctl.reason() == StopReason::done);
  LONGS_EQUAL(0, r.log_dropped);
  backend->deactivate();
}
