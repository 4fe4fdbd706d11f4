// Soak (CTest label `soak`, not in the default run; docs/reliability.md): sketchd's loop on the
// loopback backend with the real clock for at least 10 minutes (60,000 cycles at 100 Hz), as
// sketchd runs it on a robot — SCHED_FIFO 80 and locked memory (where permitted), the log
// writer thread writing the CSV — in this process, so that the allocation counter and getrusage see
// it. Checks: 0 allocations in the loop, 0 major page faults, overruns within the policy (the
// drawing ends done, not by the overrun escalation), the log complete (every cycle written, none
// dropped); prints the figures. SKETCHBOT_SOAK_S sets the length (default 600 s).
#include <CppUTest/TestHarness.h>
#include <sys/resource.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <string>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/rt/log_writer.hpp"
#include "sketchbot/rt/loop.hpp"
#include "sketchbot/rt/thread_settings.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;

TEST_GROUP(Soak){};

TEST(Soak, TenMinutesOnTheRealClock) {
  const char* env = std::getenv("SKETCHBOT_SOAK_S");
  const double want_s = env != nullptr ? std::atof(env) : 600.0;
  config::Diagnostics d("config/loopback.yaml");
  hal::backends::Setup setup = *hal::backends::load_setup(test::source("config/loopback.yaml"), d);
  config::RobotConfig& cfg = setup.robot;
  // As a robot would run it: SCHED_FIFO 80 and memory locked (warnings where not permitted).
  cfg.loop.priority = 80;
  cfg.loop.lock_memory = true;
  cfg.loop.on_permission_denied = config::PermissionPolicy::warn;
  config::Diagnostics pd("house.yaml");
  motion::Plan house = *motion::load_plan(test::source("examples/plans/house.yaml"), pd);
  const motion::PathGeometry g = *motion::path_geometry(cfg);
  // The house, drawn again and again until the path is long enough.
  motion::Plan plan = house;
  while (motion::TimedPath::build(plan, cfg.motion, g)->duration_s() < want_s) {
    for (const motion::Stroke& s : house.strokes) plan.strokes.push_back(s);
  }
  const motion::TimedPath path = *motion::TimedPath::build(plan, cfg.motion, g);
  hal::MonotonicClock clock;
  auto backend = *hal::backends::make_backend(setup, clock);
  CHECK(backend->pacing() == hal::Pacing::sleep);
  CHECK(backend->configure().ok());
  auto rtr = rt::apply_realtime(cfg.loop);
  CHECK(rtr.ok());
  for (const std::string& w : rtr->warnings) UT_PRINT(w.c_str());
  CHECK(backend->activate().ok());
  hal::JointState s;
  CHECK(backend->read(s) == hal::Status::ok);
  const rt::ControllerModel model = test::controller_model(cfg);
  rt::Controller ctl(model, g, path, backend->command_interface());
  CHECK(ctl.start(s).ok());
  const std::string dir = test::temp_dir("soak");
  core::SpscRing<motion::LogRecord> ring(8192);
  std::vector<std::string> names;
  for (const auto& j : cfg.joints) names.push_back(j.name);
  rt::LogWriter writer(ring, names);
  CHECK(writer.open(dir + "/log.csv", false, path.stroke_count(), ctl.total_time_s(), cfg.loop.cpu)
            .ok());
  rt::LoopTiming timing;
  std::atomic<bool> stop{false};
  rt::LoopOptions o;
  o.period_ns = 10'000'000;
  o.overrun_fault_after = cfg.loop.overrun.fault_after;
  o.overrun_window_cycles = cfg.loop.overrun.window_cycles;
  rusage before{}, after{};
  rt::LoopResult r;
  std::size_t allocations = 0;
  {
    test::AllocationCounter counter;
    getrusage(RUSAGE_SELF, &before);
    r = rt::run_loop(o, *backend, clock, ctl, timing, &ring, stop);
    getrusage(RUSAGE_SELF, &after);
    allocations = counter.count();
  }
  CHECK(writer.close());
  CHECK(backend->deactivate().ok());
  backend->close();
  const long major = after.ru_majflt - before.ru_majflt;
  const long minor = after.ru_minflt - before.ru_minflt;
  char line[512];
  std::snprintf(
      line, sizeof line,
      "soak: %s after %llu cycles (%.1f s), %zu allocations, %ld major / %ld minor page faults, "
      "%llu overruns (%llu missed slots), wake latency p50 %.0f us, p99 %.0f us, max "
      "%.0f us; compute p99 %.0f us, max %.0f us; %llu log rows, %llu dropped",
      rt::to_string(ctl.reason()), static_cast<unsigned long long>(r.cycles), r.controller_time_s,
      allocations, major, minor, static_cast<unsigned long long>(timing.overruns),
      static_cast<unsigned long long>(timing.missed_slots), timing.wake_latency.percentile_us(0.5),
      timing.wake_latency.percentile_us(0.99),
      static_cast<double>(timing.wake_latency.max_ns()) * 1e-3, timing.compute.percentile_us(0.99),
      static_cast<double>(timing.compute.max_ns()) * 1e-3,
      static_cast<unsigned long long>(writer.written()),
      static_cast<unsigned long long>(r.log_dropped));
  UT_PRINT(line);
  std::FILE* f =
      std::fopen((std::filesystem::temp_directory_path() / "sketchbot-soak.txt").c_str(), "w");
  if (f != nullptr) {
    std::fprintf(f, "%s\n", line);
    std::fclose(f);
  }
  CHECK(r.cycles >= static_cast<std::uint64_t>(want_s * 100));
  LONGS_EQUAL(0, allocations);
  LONGS_EQUAL(0, major);
  CHECK_TEXT(ctl.reason() == rt::StopReason::done, rt::to_string(ctl.reason()));
  LONGS_EQUAL(0, r.log_dropped);
  LONGS_EQUAL(r.cycles, writer.written());
  std::filesystem::remove_all(dir);
}
