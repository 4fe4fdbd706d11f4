// One backend cycle (read + write, simulator included) never touches the heap.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <string>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::backends;
using sketchbot::test::AllocationCounter;

TEST_GROUP(BackendAllocations){};

TEST(BackendAllocations, PositiveControlTheCounterCounts) {
  AllocationCounter counter;
  sketchbot::test::allocate_for_control(32);
  CHECK(counter.count() >= 1);
}

TEST(BackendAllocations, LoopbackCyclesAllocateNothingOverTenThousandCycles) {
  config::Diagnostics d("loopback.yaml");
  auto cfg = hal::backends::load_setup(test::source("config/loopback.yaml"), d);
  if (!cfg) FAIL(d.format_all().c_str());
  VirtualClock clock;
  std::string error;
  auto backend = *make_backend(*cfg, clock);
  CHECK(backend->configure().ok());
  CHECK(backend->activate().ok());
  JointState state;
  JointCommand cmd;
  int ok = 0;
  {
    AllocationCounter counter;
    for (int k = 0; k < 10000; ++k) {
      ok += backend->read(state) == Status::ok ? 1 : 0;
      for (std::size_t i = 0; i < backend->joint_count(); ++i) {
        cmd.position_rad[i] = 0.3 * std::sin(k * 1e-3 + static_cast<double>(i));
        cmd.kp[i] = 3.0;
        cmd.kd[i] = 0.1;
      }
      ok += backend->write(cmd) == Status::ok ? 1 : 0;
      clock.advance_ns(10'000'000);
    }
    LONGS_EQUAL(0, counter.count());
  }
  LONGS_EQUAL(20000, ok);
  CHECK(backend->deactivate().ok());
}
