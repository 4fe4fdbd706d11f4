// The loop body — backend read, controller step (path sample, 3 IK, PID, supervisor), backend
// write, stats, log push — never touches the heap over more than 10,000 cycles: on the loopback
// backend (lock-step), and on the mock backend both lock-step and hardware-paced.
#include <CppUTest/TestHarness.h>

#include <atomic>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/make_backend.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"
#include "support/alloc_counter.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using namespace sketchbot::rt;

namespace {

// Runs the whole plan on `backend` (built on `clock`) with the counter armed around run_loop.
void run_counted(const config::RobotConfig& cfg, hal::Backend& backend, hal::Clock& clock) {
  const PathGeometry g = *path_geometry(cfg);
  const TimedPath path = *TimedPath::build(test::squares(24), cfg.motion, g);  // ~11,000 cycles
  const ControllerModel model = test::controller_model(cfg);
  CHECK(backend.configure().ok() && backend.activate().ok());
  hal::JointState s;
  CHECK(backend.read(s, {}) != hal::Status::fault);
  Controller ctl(model, g, path, backend.command_interface());
  CHECK(ctl.start(s).ok());
  core::SpscRing<LogRecord> ring(1 << 15);
  LoopTiming timing;
  std::atomic<bool> stop{false};
  LoopOptions o;
  LoopResult r;
  {
    test::AllocationCounter counter;
    r = run_loop(o, backend, clock, ctl, timing, &ring, stop);
    LONGS_EQUAL(0, counter.count());
  }
  CHECK(r.refused == nullptr);
  CHECK(r.cycles >= 10000);
  CHECK(ctl.reason() == StopReason::done);
  LONGS_EQUAL(0, r.log_dropped);
  CHECK(backend.deactivate().ok());
}

}  // namespace

TEST_GROUP(LoopAllocations){};

TEST(LoopAllocations, PositiveControlTheCounterCounts) {
  test::AllocationCounter counter;
  test::allocate_for_control(16);
  CHECK(counter.count() >= 1);
}

TEST(LoopAllocations, TenThousandCyclesOnTheLoopbackBackendAllocateNothing) {
  config::RobotConfig cfg = test::loopback_config();
  hal::VirtualClock clock;
  auto backend = *hal::make_backend(cfg, clock);
  CHECK(backend->pacing() == hal::Pacing::lockstep);
  run_counted(cfg, *backend, clock);
}

TEST(LoopAllocations, TenThousandCyclesOnTheMockBackendAllocateNothing) {
  config::RobotConfig cfg = test::loopback_config();
  hal::VirtualClock clock;
  hal::MockBackend backend(hal::mock_options(cfg), clock);
  CHECK(backend.pacing() == hal::Pacing::lockstep);
  run_counted(cfg, backend, clock);
}

TEST(LoopAllocations, TenThousandHardwarePacedCyclesAllocateNothing) {
  config::RobotConfig cfg = test::loopback_config();
  hal::VirtualClock clock;
  hal::MockOptions mo = hal::mock_options(cfg);
  mo.hardware_pacing = true;
  mo.tick_ns = 10'000'000;
  mo.tick_jitter_ns = 300'000;
  hal::MockBackend backend(std::move(mo), clock);
  CHECK(backend.pacing() == hal::Pacing::hardware);
  run_counted(cfg, backend, clock);
}

TEST(LoopAllocations, TenThousandCyclesOnTheDcmBackendAndTheDcmFakeAllocateNothing) {
  // The NAO V4/V5 path: the DCM backend, its mailboxes and the DCM fake's cycle (timed-command
  // buffers, interpolation, the plant), stepped on the virtual clock by the hardware pacing.
  config::RobotConfig cfg = test::loopback_config();
  cfg.backend.type = config::BackendType::nao;
  cfg.backend.nao_interface = config::NaoInterface::dcm;
  cfg.backend.nao.dcm_link = config::DcmLink::fake;
  hal::VirtualClock clock;
  auto backend = *hal::make_backend(cfg, clock);
  CHECK(backend->pacing() == hal::Pacing::hardware);
  CHECK(backend->command_interface() == hal::CommandInterface::position);
  run_counted(cfg, *backend, clock);
}
