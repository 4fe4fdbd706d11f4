// The loop body — backend read, controller step (path sample, 3 IK, PID, supervisor), backend
// write, stats, log push — never touches the heap over more than 10,000 cycles: on the loopback
// backend (lock-step), and on the mock backend both lock-step and hardware-paced. And on every
// other path through it: a mid-stroke controlled stop, injected faults (a controlled stop, one
// that finishes at once, one that escalates during the stop), a log ring that fills on the real
// clock, the real clock's sleep, the candump recorder with its writer thread. The counter counts
// every thread (the log and recorder writers too).
#include <CppUTest/TestHarness.h>

#include <atomic>
#include <filesystem>
#include <functional>
#include <thread>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/hal/nao/buttons.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using namespace sketchbot::rt;

namespace {

// One counted run of `plan` with a ring of `ring_slots`; returns the controller's stop reason.
struct Counted {
  LoopResult result;
  StopReason reason = StopReason::none;
  Progress progress;
};
Counted run_counted_with(const config::RobotConfig& cfg, hal::Backend& backend, hal::Clock& clock,
                         const Plan& plan, LoopOptions o, std::size_t ring_slots,
                         bool drain_in_thread,
                         const std::function<void(const LogRecord&)>& on_record = {},
                         const ProbeOptions* probe = nullptr, const DrawStops* stops = nullptr) {
  const PathGeometry g = *path_geometry(cfg);
  const TimedPath path = *TimedPath::build(plan, cfg.motion, g);
  const ControllerModel model = test::controller_model(cfg);
  CHECK(backend.configure().ok() && backend.activate().ok());
  hal::JointState s;
  CHECK(backend.read(s) != hal::Status::fault);
  Controller ctl(model, g, path, backend.command_interface());
  if (probe != nullptr) ctl.set_probe(*probe);
  if (stops != nullptr) CHECK(ctl.set_stops(*stops).ok());
  CHECK(ctl.start(s).ok());
  core::SpscRing<LogRecord> ring(ring_slots);
  LoopTiming timing;
  std::atomic<bool> stop{false}, done{false}, running{false};
  Counted c;
  {
    // The consumer is started, and running, before counting (a thread's creation allocates).
    std::thread consumer;
    if (drain_in_thread) {
      consumer = std::thread([&] {
        LogRecord rec;
        running = true;
        while (!done.load()) {
          while (ring.pop(rec)) {
            if (on_record) on_record(rec);
          }
          std::this_thread::yield();
        }
      });
      // Its start-up (TLS, the sanitizer's thread registration) allocates: not counted.
      while (!running.load()) std::this_thread::yield();
    }
    {
      test::AllocationCounter counter;
      c.result = run_loop(o, backend, clock, ctl, timing, &ring, stop);
      LONGS_EQUAL(0, counter.count());
    }
    done = true;
    if (consumer.joinable()) consumer.join();
  }
  c.reason = ctl.reason();
  c.progress = ctl.progress();
  (void)backend.deactivate();
  return c;
}

// The whole of a long plan (about 11,000 cycles), which must end done with nothing dropped.
void run_counted(const config::RobotConfig& cfg, hal::Backend& backend, hal::Clock& clock) {
  const Counted c = run_counted_with(cfg, backend, clock, test::squares(24), {}, 1 << 15, false);
  CHECK(c.result.refused == nullptr);
  CHECK(c.result.cycles >= 10000);
  CHECK(c.reason == StopReason::done);
  LONGS_EQUAL(0, c.result.log_dropped);
}

}  // namespace

TEST_GROUP(LoopAllocations){};

TEST(LoopAllocations, AMidStrokeControlledStopAllocatesNothing) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  LoopOptions o;
  o.max_cycles = 2500;  // mid-drawing: pen up, hold, finish
  const Counted c = run_counted_with(cfg, *backend, clock, test::squares(24), o, 1 << 15, false);
  CHECK(c.result.hit_cycle_limit);
  CHECK(c.result.cycles > 2500 && c.result.cycles < 2700);
}

TEST(LoopAllocations, APauseAndItsContinuationAllocateNothing) {
  // The log's reader asks for the pause 3 s into the drawing and lets it go at 6 s.
  hal::backends::Setup setup = test::loopback_setup();
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  std::atomic<bool> pause{false};
  LoopOptions o;
  o.pause = &pause;
  const Counted c = run_counted_with(setup.robot, *backend, clock, test::squares(2), o, 64, true,
                                     [&](const LogRecord& r) { pause = r.t_s >= 3 && r.t_s < 6; });
  CHECK(c.reason == StopReason::done);
  LONGS_EQUAL(1, c.progress.pauses);
  CHECK(c.progress.paused_s > 2.5);
}

TEST(LoopAllocations, ATouchOffAllocatesNothing) {
  // Two points on the loopback arm, which has no table: down the whole travel at the first,
  // back up, and the stop for no contact.
  hal::backends::Setup setup = test::loopback_setup();
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  const test::TwoPointTouchOff t;
  const Counted c =
      run_counted_with(setup.robot, *backend, clock, t.dots, {}, 1 << 15, false, {}, &t.probe);
  CHECK(c.reason == StopReason::no_contact);
}

TEST(LoopAllocations, InjectedFaultsAllocateNothingOnTheirWayToTheSafeState) {
  struct Case {
    hal::mit::sim::Fault fault;
    StopReason reason;
  };
  // loopback.yaml's joints drive their actuators directly (direction 1, gear 1, no offset).
  const config::RobotConfig names = test::loopback_config();
  auto fault = [&](hal::mit::sim::FaultKind k, const char* joint, double offset = 0) {
    hal::mit::sim::Fault f;
    f.kind = k;
    for (std::size_t i = 0; i < names.joints.size(); ++i) {
      if (names.joints[i].name == joint) f.joint = static_cast<int>(i);
    }
    f.active.from = 1500;
    f.offset_rad = offset;
    return f;
  };
  const Case cases[] = {
      // a controlled stop (tracking), a finish at once (the backend's saturated-reply fault),
      // a feedback timeout, and a joint-limit stop
      {fault(hal::mit::sim::FaultKind::stuck_encoder, "RElbowRoll"), StopReason::tracking_error},
      {fault(hal::mit::sim::FaultKind::nan, "RElbowYaw"), StopReason::backend_fault},
      {fault(hal::mit::sim::FaultKind::garbage, "RWristYaw"), StopReason::feedback_timeout},
      {fault(hal::mit::sim::FaultKind::encoder_offset, "RElbowRoll", 3.0), StopReason::joint_limit},
  };
  for (const Case& k : cases) {
    hal::backends::Setup setup = test::loopback_setup();
    config::RobotConfig& cfg = setup.robot;
    test::loopback_options(setup).faults = {k.fault};
    hal::VirtualClock clock;
    auto backend = *hal::backends::make_backend(setup, clock);
    const Counted c = run_counted_with(cfg, *backend, clock, test::squares(24), {}, 1 << 15, false);
    CHECK_TEXT(c.reason == k.reason, to_string(c.reason));
  }
}

TEST(LoopAllocations, ANewFaultDuringTheStopEscalatesWithoutAllocating) {
  // The stop for --cycles starts at 1500; a slipped encoder at ~1520 trips the joint limit in
  // it: limp at once.
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::mit::sim::Fault f;
  f.kind = hal::mit::sim::FaultKind::encoder_offset;
  f.joint = 3;  // RElbowRoll
  f.active.from = 1522;
  f.offset_rad = 3.0;
  test::loopback_options(setup).faults = {f};
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  LoopOptions o;
  o.max_cycles = 1500;
  const Counted c = run_counted_with(cfg, *backend, clock, test::squares(24), o, 1 << 15, false);
  CHECK(c.reason == StopReason::joint_limit);
  CHECK(c.result.cycles < 1500 + 40);
}

TEST(LoopAllocations, TheRealClockSleepAndAFullRingAllocateNothing) {
  // The real clock (clock_nanosleep to each deadline) at 2 ms, and a 16-record ring nobody
  // drains: the loop drops and counts, without allocating.
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  cfg.safety.stop_lift_s = 0.05;
  cfg.safety.stop_hold_s = 0.05;
  hal::MonotonicClock clock;
  hal::mock::MockBackend backend(hal::mock::mock_options(cfg), clock);
  CHECK(backend.pacing() == hal::Pacing::sleep);
  LoopOptions o;
  o.period_ns = 2'000'000;
  o.max_cycles = 400;
  o.overrun_fault_after = 1000000;
  o.overrun_window_cycles = 1000000;
  const Counted c = run_counted_with(cfg, backend, clock, test::squares(4), o, 16, false);
  CHECK(c.result.cycles > 400);
  LONGS_EQUAL(c.result.cycles - 16, c.result.log_dropped);
}

TEST(LoopAllocations, TheVirtualClocksBackPressureAllocatesNothing) {
  // A 16-record ring and a consumer thread: the loop waits for it instead of dropping.
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  const Counted c = run_counted_with(cfg, *backend, clock, test::squares(4), {}, 16, true);
  LONGS_EQUAL(0, c.result.log_dropped);
  CHECK(c.reason == StopReason::done);
}

TEST(LoopAllocations, TheCandumpRecorderAllocatesNothing) {
  // The loopback backend recording its bus: frames into the recorder's ring, its writer thread
  // formatting candump lines into the file.
  const std::string dir = test::temp_dir("alloc-candump");
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  test::loopback_options(setup).record_candump = dir + "/bus.log";
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  const Counted c = run_counted_with(cfg, *backend, clock, test::squares(4), {}, 1 << 15, false);
  CHECK(c.reason == StopReason::done);
  backend->close();
  CHECK(test::read_file(dir + "/bus.log").size() > 100000);
  std::filesystem::remove_all(dir);
}

TEST(LoopAllocations, PositiveControlTheCounterCounts) {
  test::AllocationCounter counter;
  test::allocate_for_control(16);
  CHECK(counter.count() >= 1);
}

TEST(LoopAllocations, TenThousandCyclesOnTheLoopbackBackendAllocateNothing) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  CHECK(backend->pacing() == hal::Pacing::lockstep);
  run_counted(cfg, *backend, clock);
}

TEST(LoopAllocations, TenThousandCyclesOnTheMockBackendAllocateNothing) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  hal::mock::MockBackend backend(hal::mock::mock_options(cfg), clock);
  CHECK(backend.pacing() == hal::Pacing::lockstep);
  run_counted(cfg, backend, clock);
}

TEST(LoopAllocations, TenThousandHardwarePacedCyclesAllocateNothing) {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  hal::mock::MockOptions mo = hal::mock::mock_options(cfg);
  mo.hardware_pacing = true;
  mo.tick_ns = 10'000'000;
  mo.tick_jitter_ns = 300'000;
  hal::mock::MockBackend backend(std::move(mo), clock);
  CHECK(backend.pacing() == hal::Pacing::hardware);
  run_counted(cfg, backend, clock);
}

TEST(LoopAllocations, TenThousandCyclesOnTheDcmBackendAndTheDcmFakeAllocateNothing) {
  // The NAO V4/V5 path: the DCM backend, its mailboxes and the DCM fake's cycle (timed-command
  // buffers, interpolation, the plant), stepped on the virtual clock by the hardware pacing.
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  // The loopback arm's joints (NAO names) driven through the DCM fake instead.
  hal::nao::NaoSettings nao =
      std::get<hal::nao::NaoSettings>(test::shipped_setup("nao-v5.yaml").backend);
  nao.link = hal::nao::DcmLinkKind::fake;
  setup.backend = nao;
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  CHECK(backend->pacing() == hal::Pacing::hardware);
  CHECK(backend->command_interface() == hal::CommandInterface::position);
  run_counted(cfg, *backend, clock);
}

TEST(LoopAllocations, APenChangeAndTheRobotsButtonAllocateNothing) {
  // The DCM fake's head button pauses the drawing (at 3 s) and goes on (at 5 s); the plan's
  // second pen parks the arm until the log's reader toggles the pause, 1 s into the wait; a
  // long chest press (at 40 s, after the drawing) changes nothing.
  hal::backends::Setup setup = test::loopback_setup();
  hal::nao::NaoSettings nao =
      std::get<hal::nao::NaoSettings>(test::shipped_setup("nao-v5.yaml").backend);
  nao.link = hal::nao::DcmLinkKind::fake;
  nao.fake.presses = {*hal::nao::parse_press("head-front@3"),
                      *hal::nao::parse_press("head-front@5")};
  setup.backend = nao;
  hal::VirtualClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  Plan plan = test::squares(2);
  plan.pens = {{"a", "#000000"}, {"b", "#ff0000"}};
  for (std::size_t k = 2; k < plan.strokes.size(); ++k) plan.strokes[k].pen = 1;
  DrawStops stops;
  stops.count = 1;
  stops.at[0] = {1, false};
  std::atomic<bool> pause{false};
  LoopOptions o;
  o.pause = &pause;
  double parked_since = -1;
  const Counted c = run_counted_with(
      setup.robot, *backend, clock, plan, o, 64, true,
      [&](const LogRecord& r) {
        if (r.phase == Phase::change && parked_since < 0) parked_since = r.t_s;
        if (parked_since >= 0 && r.t_s > parked_since + 4) pause = true;  // go on
      },
      nullptr, &stops);
  CHECK_TEXT(c.reason == StopReason::done, to_string(c.reason));
  LONGS_EQUAL(2, c.result.button_presses);
  LONGS_EQUAL(1, c.progress.pauses);
  LONGS_EQUAL(1, c.progress.changes);
}
