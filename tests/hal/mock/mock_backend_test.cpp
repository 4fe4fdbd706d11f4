// The mock backend: an ideal actuator, its pacing on each clock, and every scheduled fault.
#include <CppUTest/TestHarness.h>

#include <fstream>
#include <string>
#include <vector>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/mock/mock_backend.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mock;
using namespace sketchbot::hal::backends;

namespace {

MockOptions two_joints() {
  MockOptions o;
  o.joint_names = {"a", "b"};
  o.initial_position_rad = {0.25, -0.5};
  return o;
}

void write_text(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

JointCommand at(double a, double b) {
  JointCommand c;
  c.position_rad = {a, b};
  c.velocity_rad_s = {0.1, 0.2};
  return c;
}

}  // namespace

TEST_GROUP(MockBackend) {
  VirtualClock clock;
  JointState s;
};

TEST(MockBackend, IsWhereItWasLastCommanded) {
  MockBackend m(two_joints(), clock);
  CHECK(m.pacing() == Pacing::lockstep);
  CHECK(m.configure().ok() && m.activate().ok());
  CHECK(m.read(s) == Status::ok);
  DOUBLES_EQUAL(0.25, s.position_rad[0], 0);
  DOUBLES_EQUAL(-0.5, s.position_rad[1], 0);
  CHECK(m.write(at(1.0, 2.0)) == Status::ok);
  CHECK(m.read(s) == Status::ok);
  DOUBLES_EQUAL(1.0, s.position_rad[0], 0);
  DOUBLES_EQUAL(2.0, s.position_rad[1], 0);
  DOUBLES_EQUAL(0.2, s.velocity_rad_s[1], 0);
  CHECK(m.active());
  CHECK(m.deactivate().ok());
  CHECK(!m.active());
  const BackendReport r = m.report();
  CHECK(r.fault.empty());
  LONGS_EQUAL(4, r.counters.size());
  STRCMP_EQUAL("reads", r.counters[0].first.c_str());
  DOUBLES_EQUAL(2, r.counters[0].second, 0);
  STRCMP_EQUAL("mock.energised", r.counters[3].first.c_str());
  DOUBLES_EQUAL(0, r.counters[3].second, 0);
}

TEST(MockBackend, PacingFollowsTheClockUnlessHardwarePaced) {
  MonotonicClock real;
  CHECK(MockBackend(two_joints(), real).pacing() == Pacing::sleep);
  CHECK(MockBackend(two_joints(), clock).pacing() == Pacing::lockstep);
  MockOptions o = two_joints();
  o.hardware_pacing = true;
  CHECK(MockBackend(o, clock).pacing() == Pacing::hardware);
  CHECK(MockBackend(o, real).pacing() == Pacing::hardware);
}

TEST(MockBackend, HardwarePacedReadsWaitForTheNextTickOnAVirtualClock) {
  MockOptions o = two_joints();
  o.hardware_pacing = true;
  o.tick_ns = 12'000'000;
  MockBackend m(o, clock);
  CHECK(m.configure().ok() && m.activate().ok());
  const std::int64_t t0 = clock.now_ns();
  for (int k = 1; k <= 5; ++k) {
    CHECK(m.read(s) == Status::ok);
    LONGS_EQUAL(t0 + k * 12'000'000, clock.now_ns());
  }
  // Late by 30 ms: the ticks that passed are gone, the next one on the grid comes.
  clock.advance_ns(30'000'000);
  CHECK(m.read(s) == Status::ok);
  LONGS_EQUAL(t0 + 8 * 12'000'000, clock.now_ns());  // 72 and 84 ms passed, 96 comes
}

TEST(MockBackend, HardwarePacedReadsWaitOnTheRealClock) {
  MonotonicClock real;
  MockOptions o = two_joints();
  o.hardware_pacing = true;
  o.tick_ns = 5'000'000;
  MockBackend m(o, real);
  CHECK(m.configure().ok() && m.activate().ok());
  const std::int64_t t0 = real.now_ns();
  for (int k = 0; k < 4; ++k) CHECK(m.read(s) == Status::ok);
  CHECK(real.now_ns() - t0 >= 20'000'000);
}

TEST(MockBackend, JitterIsBoundedAndRepeatable) {
  MockOptions o = two_joints();
  o.hardware_pacing = true;
  o.tick_ns = 10'000'000;
  o.tick_jitter_ns = 1'000'000;
  std::vector<std::int64_t> first, second;
  for (auto* out : {&first, &second}) {
    VirtualClock c;
    MockBackend m(o, c);
    CHECK(m.configure().ok() && m.activate().ok());
    for (int k = 1; k <= 200; ++k) {
      CHECK(m.read(s) == Status::ok);
      const std::int64_t off = c.now_ns() - k * 10'000'000;
      CHECK(off >= -1'000'000 && off <= 1'000'000);
      out->push_back(c.now_ns());
    }
  }
  CHECK(first == second);
  CHECK(first[1] - first[0] != first[2] - first[1] || first[3] - first[2] != first[2] - first[1]);
}

TEST(MockBackend, DroppedRepliesKeepTheStateAndDegrade) {
  MockOptions o = two_joints();
  o.drop_window.from = 2;
  o.drop_window.count = 2;
  o.drop_every = 10;
  MockBackend m(o, clock);
  CHECK(m.configure().ok() && m.activate().ok());
  Status seen[12];
  for (int k = 0; k < 12; ++k) {
    seen[k] = m.read(s);
    CHECK(m.write(at(k, -k)) == Status::ok);
  }
  for (int k = 0; k < 12; ++k) {
    const bool dropped = k == 2 || k == 3 || k == 9;
    CHECK_TEXT(seen[k] == (dropped ? Status::degraded : Status::ok), std::to_string(k).c_str());
  }
  LONGS_EQUAL(3, m.dropped());
}

TEST(MockBackend, ScheduledFaultsLatchAndAreReported) {
  MockOptions o = two_joints();
  o.read_fault_at_cycle = 3;
  MockBackend m(o, clock);
  CHECK(m.configure().ok() && m.activate().ok());
  for (int k = 0; k < 3; ++k) CHECK(m.read(s) == Status::ok);
  CHECK(m.read(s) == Status::fault);
  CHECK(m.read(s) == Status::fault);
  STRCMP_EQUAL("mock: read fault injected (read_fault_at_cycle)", m.report().fault.c_str());

  MockOptions w = two_joints();
  w.write_fault_at_cycle = 1;
  MockBackend mw(w, clock);
  CHECK(mw.configure().ok() && mw.activate().ok());
  CHECK(mw.write(at(1, 1)) == Status::ok);
  CHECK(mw.write(at(2, 2)) == Status::fault);
  CHECK(mw.read(s) == Status::ok);
  DOUBLES_EQUAL(1.0, s.position_rad[0], 0);  // the failed command never arrived
}

TEST(MockBackend, WriteDelayMovesTheClock) {
  MockOptions o = two_joints();
  o.write_delay_ns = 3'000'000;
  o.delay_window.from = 1;
  o.delay_window.count = 2;
  MockBackend m(o, clock);
  CHECK(m.configure().ok() && m.activate().ok());
  std::int64_t before = clock.now_ns();
  for (int k = 0; k < 4; ++k) {
    CHECK(m.write(at(0, 0)) == Status::ok);
    const std::int64_t took = clock.now_ns() - before;
    LONGS_EQUAL(k == 1 || k == 2 ? 3'000'000 : 0, took);
    before = clock.now_ns();
  }
}

TEST(MockBackend, TheLifecycleCanFailOnRequestAndOutOfOrder) {
  MockOptions o = two_joints();
  MockBackend unconfigured(o, clock);
  CHECK(!unconfigured.activate());
  CHECK(unconfigured.read(s) == Status::fault);
  CHECK(unconfigured.write(at(0, 0)) == Status::fault);
  o.fail_activate = true;
  MockBackend a(o, clock);
  CHECK(a.configure().ok());
  const Result<> r = a.activate();
  STRCMP_EQUAL("mock: activate() fails (fail_activate is set)", r.error().c_str());
  o.fail_activate = false;
  o.fail_deactivate = true;
  MockBackend d(o, clock);
  CHECK(d.configure().ok() && d.activate().ok());
  STRCMP_EQUAL("mock: deactivate() fails (fail_deactivate is set)", d.deactivate().error().c_str());
  MockOptions none;
  CHECK(!MockBackend(none, clock).configure());
}

TEST(MockBackend, TheFactoryBuildsItFromAConfig) {
  const std::string yaml = test::read_file(test::source("config/loopback.yaml"));
  const auto at_backend = yaml.find("\nbackend:");
  CHECK(at_backend != std::string::npos);
  // Replace the backend block (up to the next top-level key) with a mock one.
  auto next = yaml.find("\n", at_backend + 1);
  while (next != std::string::npos && next + 1 < yaml.size() &&
         (yaml[next + 1] == ' ' || yaml[next + 1] == '#' || yaml[next + 1] == '\n')) {
    next = yaml.find("\n", next + 1);
  }
  const std::string mock_yaml =
      yaml.substr(0, at_backend) +
      "\nbackend:\n  type: mock\n  mock: {pacing: hardware, tick_s: 0.012, tick_jitter_s: 0.001,"
      " drop_every: 7, command_interface: position}" +
      (next == std::string::npos ? std::string("\n") : yaml.substr(next));
  const std::string dir = test::temp_dir("mock-cfg");
  const std::string path = dir + "/mock.yaml";
  write_text(path, mock_yaml);
  config::Diagnostics d(path);
  auto cfg = hal::backends::load_setup(path, d);
  if (!cfg) FAIL(d.format_all().c_str());
  CHECK(backend_type(cfg->backend) == "mock");
  auto be = make_backend(*cfg, clock);
  CHECK(be.ok());
  CHECK((*be)->pacing() == Pacing::hardware);
  CHECK((*be)->command_interface() == CommandInterface::position);
  LONGS_EQUAL(cfg->robot.joints.size(), (*be)->joint_count());
  const MockOptions o = std::get<MockOptions>(cfg->backend);
  LONGS_EQUAL(12'000'000, o.tick_ns);
  LONGS_EQUAL(1'000'000, o.tick_jitter_ns);
  LONGS_EQUAL(7, o.drop_every);
  // Initial positions at hold_rad (else 0) inside the limits.
  for (std::size_t i = 0; i < cfg->robot.joints.size(); ++i) {
    const auto& j = cfg->robot.joints[i];
    CHECK(o.initial_position_rad[i] >= j.min_rad && o.initial_position_rad[i] <= j.max_rad);
  }
}

TEST(MockBackend, BadMockSettingsAreNamedByLineAndColumn) {
  const std::string dir = test::temp_dir("mock-bad");
  const std::string path = dir + "/bad.yaml";
  std::string yaml = test::read_file(test::source("config/loopback.yaml"));
  const auto at_backend = yaml.find("\nbackend:");
  yaml = yaml.substr(0, at_backend) +
         "\nbackend:\n  type: mock\n  mock:\n    pacing: sometimes\n    tick_s: 0\n";
  write_text(path, yaml);
  config::Diagnostics d(path);
  CHECK(!hal::backends::load_setup(path, d));
  const std::string all = d.format_all();
  STRCMP_CONTAINS("backend.mock.pacing", all.c_str());
  STRCMP_CONTAINS("backend.mock.tick_s", all.c_str());
  STRCMP_CONTAINS(path.c_str(), all.c_str());
}
