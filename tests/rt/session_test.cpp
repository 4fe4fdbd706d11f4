// The start-up/shutdown sequence around the loop, on the mock backend: every step in order,
// deactivation on every path out of an activated backend, and its failure reported.
#include <CppUTest/TestHarness.h>

#include <atomic>
#include <chrono>
#include <string>
#include <thread>
#include <vector>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "sketchbot/rt/session.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using namespace sketchbot::rt;

namespace {

// Records the lifecycle calls of the mock it wraps.
class Recording final : public hal::Backend {
 public:
  Recording(hal::mock::MockOptions o, hal::Clock& clock, std::vector<std::string>& log)
      : mock_(std::move(o), clock), log_(log) {}
  [[nodiscard]] std::string_view name() const noexcept override { return "recording"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return mock_.joint_count(); }
  [[nodiscard]] hal::CommandInterface command_interface() const noexcept override {
    return mock_.command_interface();
  }
  [[nodiscard]] hal::Pacing pacing() const noexcept override { return mock_.pacing(); }
  Result<> configure() override {
    log_.push_back("configure");
    return mock_.configure();
  }
  Result<> activate() override {
    log_.push_back("activate");
    return mock_.activate();
  }
  hal::Status read(hal::JointState& s) noexcept override {
    ++reads_;
    return mock_.read(s);
  }
  hal::Status write(const hal::JointCommand& c) noexcept override { return mock_.write(c); }
  Result<> deactivate() override {
    log_.push_back("deactivate");
    return mock_.deactivate();
  }
  void close() noexcept override { log_.push_back("close"); }
  [[nodiscard]] hal::BackendReport report() const override { return mock_.report(); }
  int reads_ = 0;

 private:
  hal::mock::MockBackend mock_;
  std::vector<std::string>& log_;
};

struct Rig {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  PathGeometry g = *path_geometry(cfg);
  TimedPath path = *TimedPath::build(test::squares(1), cfg.motion, g);
  ControllerModel model = test::controller_model(cfg);
  hal::VirtualClock clock;
  std::vector<std::string> log;
  LoopTiming timing;
  std::atomic<bool> stop{false};

  Rig() {
    cfg.loop.lock_memory = false;  // the tests need no real-time settings
    cfg.loop.priority = 0;
    cfg.loop.cpu = -1;
  }
  SessionResult run(hal::mock::MockOptions o, SessionSteps steps = {}) {
    Recording be(std::move(o), clock, log);
    Controller ctl(model, g, path, be.command_interface());
    SessionSteps s = steps;
    auto prepare = steps.prepare;
    s.prepare = [&, prepare]() -> Result<> {
      log.push_back("prepare");
      return prepare ? prepare() : ok();
    };
    auto started = steps.started;
    s.started = [&, started]() -> Result<> {
      log.push_back("started");
      return started ? started() : ok();
    };
    s.realtime_applied = [&](const RealtimeReport&) { log.push_back("realtime"); };
    SessionResult r = run_session({be, clock, cfg.loop, {}, ctl, timing, nullptr, stop}, s);
    reason = ctl.reason();
    return r;
  }
  std::string sequence() const {
    std::string s;
    for (const auto& e : log) s += (s.empty() ? "" : " ") + e;
    return s;
  }
  StopReason reason = StopReason::none;
};

}  // namespace

TEST_GROUP(Session){};

TEST(Session, RunsEveryStepInOrderAndEndsDeactivatedAndClosed) {
  Rig rig;
  const SessionResult r = rig.run(hal::mock::mock_options(rig.cfg));
  CHECK_TEXT(r.startup.ok(), r.startup.error().c_str());
  CHECK(r.ran);
  CHECK(r.was_active);
  CHECK(r.deactivated.ok());
  CHECK(rig.reason == StopReason::done);
  STRCMP_EQUAL("configure prepare realtime activate started deactivate close",
               rig.sequence().c_str());
  CHECK(r.loop.cycles > 100);
  DOUBLES_EQUAL(static_cast<double>(r.loop.cycles), r.backend.counters[1].second, 0);  // writes
}

TEST(Session, TheGapFromActivateToTheLoopIsMeasured) {
  // Between activate() and the first cycle the backend is energised and nothing commands it:
  // only the first read, the controller's start and the `started` step lie there (sketchd opens
  // its log in `prepare`, before activate(); the order is RunsEveryStepInOrder's). Wall time,
  // so only its lower bounds are asserted: a loaded machine may preempt the test anywhere.
  Rig rig;
  const SessionResult r = rig.run(hal::mock::mock_options(rig.cfg));
  CHECK(r.ran);
  CHECK(r.startup_gap_ns >= 0);
  UT_PRINT(("start-up gap on the mock: " +
            std::to_string(static_cast<double>(r.startup_gap_ns) * 1e-6) + " ms")
               .c_str());
  // A slow `started` step shows in it.
  Rig slow;
  SessionSteps steps;
  steps.started = [] {
    std::this_thread::sleep_for(std::chrono::milliseconds(30));
    return ok();
  };
  const SessionResult s = slow.run(hal::mock::mock_options(slow.cfg), steps);
  CHECK(s.startup_gap_ns >= 30'000'000);
  // No loop, no gap.
  Rig failing;
  hal::mock::MockOptions o = hal::mock::mock_options(failing.cfg);
  o.fail_activate = true;
  CHECK(failing.run(o).startup_gap_ns < 0);
}

TEST(Session, AFailedDeactivateIsReportedNotSwallowed) {
  Rig rig;
  hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
  o.fail_deactivate = true;
  const SessionResult r = rig.run(o);
  CHECK(r.ran);
  CHECK(!r.deactivated.ok());
  STRCMP_EQUAL("deactivate: mock: deactivate() fails (fail_deactivate is set)",
               r.deactivated.error().c_str());
}

TEST(Session, EachStartUpFailureStopsThereAndDeactivatesWhatWasActivated) {
  {
    Rig rig;
    hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
    o.joint_names.clear();
    const SessionResult r = rig.run(o);
    CHECK(!r.ran);
    STRCMP_CONTAINS("backend: mock: expected 1 to 8 joints", r.startup.error().c_str());
    STRCMP_EQUAL("configure close", rig.sequence().c_str());
  }
  {
    Rig rig;
    SessionSteps s;
    s.prepare = [] { return Result<>(fail("the log folder is read-only")); };
    const SessionResult r = rig.run(hal::mock::mock_options(rig.cfg), s);
    STRCMP_EQUAL("the log folder is read-only", r.startup.error().c_str());
    STRCMP_EQUAL("configure prepare close", rig.sequence().c_str());
    CHECK(!r.was_active);
  }
  {
    Rig rig;
    hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
    o.fail_activate = true;
    const SessionResult r = rig.run(o);
    STRCMP_EQUAL("backend: mock: activate() fails (fail_activate is set)",
                 r.startup.error().c_str());
    // Part of an arm may have been energised before activate() failed: deactivate anyway.
    STRCMP_EQUAL("configure prepare realtime activate deactivate close", rig.sequence().c_str());
  }
  {
    Rig rig;
    hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
    o.read_fault_at_cycle = 0;
    const SessionResult r = rig.run(o);
    STRCMP_EQUAL("the backend's first read failed", r.startup.error().c_str());
    STRCMP_EQUAL("configure prepare realtime activate deactivate close", rig.sequence().c_str());
    CHECK(r.was_active);
  }
  {
    Rig rig;
    SessionSteps s;
    s.started = [] { return Result<>(fail("cannot create the log")); };
    const SessionResult r = rig.run(hal::mock::mock_options(rig.cfg), s);
    STRCMP_EQUAL("cannot create the log", r.startup.error().c_str());
    STRCMP_EQUAL("configure prepare realtime activate started deactivate close",
                 rig.sequence().c_str());
    CHECK(!r.ran);
  }
}

TEST(Session, TheFirstStateMustBeCompleteBeforeAMoveIsPlannedFromIt) {
  {
    // Three lost replies at start-up: read again until a complete state comes.
    Rig rig;
    hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
    o.drop_window.from = 0;
    o.drop_window.count = 3;
    const SessionResult r = rig.run(o);
    CHECK_TEXT(r.startup.ok(), r.startup.error().c_str());
    CHECK(r.ran);
  }
  {
    // Nothing complete within ten reads: no start, and the backend deactivated.
    Rig rig;
    hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
    o.drop_window.from = 0;
    o.drop_window.count = 50;
    const SessionResult r = rig.run(o);
    STRCMP_CONTAINS("no complete state in 10 reads", r.startup.error().c_str());
    CHECK(!r.ran);
    STRCMP_EQUAL("configure prepare realtime activate deactivate close", rig.sequence().c_str());
  }
}

TEST(Session, ABackendFaultInTheLoopStillEndsDeactivated) {
  Rig rig;
  hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
  o.read_fault_at_cycle = 200;
  const SessionResult r = rig.run(o);
  CHECK(r.ran);
  CHECK(rig.reason == StopReason::backend_fault);
  STRCMP_EQUAL("mock: read fault injected (read_fault_at_cycle)", r.backend.fault.c_str());
  STRCMP_EQUAL("configure prepare realtime activate started deactivate close",
               rig.sequence().c_str());
}

TEST(Session, RealTimeSettingsRefusedUnderRefuseStopBeforeActivate) {
  Rig rig;
  // No machine has CPU 1000: pinning is refused even for root.
  rig.cfg.loop.cpu = 1000;
  rig.cfg.loop.on_permission_denied = config::PermissionPolicy::refuse;
  const SessionResult r = rig.run(hal::mock::mock_options(rig.cfg));
  CHECK(!r.ran);
  STRCMP_CONTAINS("CPU affinity 1000", r.startup.error().c_str());
  STRCMP_CONTAINS("loop.on_permission_denied is 'refuse'", r.startup.error().c_str());
  STRCMP_EQUAL("configure prepare close", rig.sequence().c_str());
}

TEST(Session, AHardwarePacedRunMeasuresEveryCycleFromTheStartUpTick) {
  Rig rig;
  hal::mock::MockOptions o = hal::mock::mock_options(rig.cfg);
  o.hardware_pacing = true;
  o.tick_ns = 12'000'000;
  const SessionResult r = rig.run(o);
  CHECK(r.ran);
  CHECK(rig.reason == StopReason::done);
  // The first cycle's dt is measured from the start-up read's tick, like every other one.
  LONGS_EQUAL(r.loop.cycles, rig.timing.tick_interval.count());
  LONGS_EQUAL(12'000'000, rig.timing.tick_interval.min_ns());
  LONGS_EQUAL(12'000'000, rig.timing.tick_interval.max_ns());
  DOUBLES_EQUAL(static_cast<double>(r.loop.cycles) * 0.012, r.loop.controller_time_s, 1e-9);
}
