// The LoLA backend against LoLA's simulated server side (in this process, in its own thread,
// on the real clock: LoLA's 12 ms cycle): the lifecycle with both stiffness ramps, missed
// packets, a reconnect, temperature status, and zero allocations per tick.
#include <CppUTest/TestHarness.h>

#include <unistd.h>

#include <atomic>
#include <filesystem>
#include <string>
#include <thread>

#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/lola_backend.hpp"
#include "sketchbot/hal/nao/sim/lola_server.hpp"
#include "support/alloc_counter.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::nao;

namespace {

std::string socket_path(const char* tag) {
  return "/tmp/sketchbot-lola-" + std::string(tag) + "-" + std::to_string(::getpid());
}

NaoArmOptions arm() {
  NaoArmOptions a;
  a.joint_names = {"RShoulderPitch", "RShoulderRoll", "RElbowYaw", "RElbowRoll", "RWristYaw"};
  const double lo[] = {-2.0857, -1.3265, -2.0857, 0.0349, -1.8239};
  const double hi[] = {2.0857, 0.3142, 2.0857, 1.5446, 1.8239};
  for (std::size_t i = 0; i < 5; ++i) {
    a.min_rad[i] = lo[i];
    a.max_rad[i] = hi[i];
    a.stiffness[i] = 0.8;
  }
  a.ramp_s = 0.12;  // 10 packets
  return a;
}

// The server in its own thread for the test's lifetime.
struct Server {
  explicit Server(sim::LolaServerOptions o) : server(std::move(o)) {
    const auto r = server.open();
    CHECK_TEXT(r.ok(), r ? "" : r.error().c_str());
    thread = std::thread([this] { server.run(stop); });
  }
  ~Server() { finish(); }
  void finish() {
    stop.store(true);
    if (thread.joinable()) thread.join();
  }
  sim::LolaServer server;
  std::atomic<bool> stop{false};
  std::thread thread;
};

LolaOptions options(const std::string& path) {
  LolaOptions o;
  o.socket_path = path;
  o.arm = arm();
  o.missed_packets_fault = 3;
  o.connect_timeout_s = 2.0;
  return o;
}

int idx(const char* name) {
  return joint_index(name);
}

// Runs n ticks, commanding `q` for every joint at its stiffness; returns the worst status.
Status run_ticks(LolaBackend& b, int n, double q_elbow, JointState& s) {
  MonotonicClock clock;
  Status worst_status = Status::ok;
  for (int i = 0; i < n; ++i) {
    const Status r = b.read(s, Tick{clock.now_ns(), kLolaCycleNs});
    worst_status = worst(worst_status, r);
    if (r == Status::fault) break;
    JointCommand c{};
    for (std::size_t j = 0; j < 5; ++j) {
      c.position_rad[j] = s.position_rad[j];
      c.stiffness[j] = 0.8;
    }
    c.position_rad[3] = q_elbow;
    worst_status = worst(worst_status, b.write(c, Tick{clock.now_ns(), kLolaCycleNs}));
  }
  return worst_status;
}

}  // namespace

TEST_GROUP(LolaBackend){};

TEST(LolaBackend, RefusesAVirtualClock) {
  VirtualClock clock;
  LolaBackend b(options(socket_path("virtual")), clock);
  const auto r = b.configure();
  CHECK_FALSE(r.ok());
  CHECK(r.error().find("real time") != std::string::npos);
}

TEST(LolaBackend, ConnectFailureSaysWhy) {
  MonotonicClock clock;
  LolaOptions o = options(socket_path("absent"));
  o.connect_timeout_s = 0.05;
  LolaBackend b(o, clock);
  CHECK(b.configure().ok());
  const auto r = b.activate();
  CHECK_FALSE(r.ok());
  CHECK(r.error().find("cannot connect") != std::string::npos);
  CHECK(b.deactivate().ok());  // nothing was energised
}

TEST(LolaBackend, LifecycleRampsStiffnessUpAndDownAndTracks) {
  const std::string path = socket_path("life");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.plant.initial_rad[static_cast<std::size_t>(idx("HeadYaw"))] = 0.3;
  Server srv(so);
  MonotonicClock clock;
  LolaOptions o = options(path);
  o.arm.other_stiffness[static_cast<std::size_t>(idx("HeadYaw"))] = 0.4;  // hold the head
  LolaBackend b(o, clock);
  CHECK(b.configure().ok());
  const auto a = b.activate();
  CHECK_TEXT(a.ok(), a ? "" : a.error().c_str());
  JointState s;
  LONGS_EQUAL(static_cast<int>(Status::ok), static_cast<int>(run_ticks(b, 60, 0.9, s)));
  DOUBLES_EQUAL(0.9, s.position_rad[3], 0.01);  // RElbowRoll got there (12-bit encoder)
  DOUBLES_EQUAL(1.0, s.position_rad[0], 0.01);  // RShoulderPitch held where it stood
  CHECK(b.deactivate().ok());
  srv.finish();
  const sim::LolaServerStats& st = srv.server.stats();
  for (std::size_t k = 0; k < kJointCount; ++k) DOUBLES_EQUAL(0.0, st.final_stiffness[k], 0);
  DOUBLES_EQUAL(0.3, st.final_position[static_cast<std::size_t>(idx("HeadYaw"))], 0.01);
  CHECK(st.replies >= 60 + 10 + 10);
  LONGS_EQUAL(0, st.garbage);
  const BackendReport rep = b.report();
  STRCMP_EQUAL("", rep.fault.c_str());
}

TEST(LolaBackend, MidRunStiffnessIsTheTargetAndOthersAreLimp) {
  const std::string path = socket_path("mid");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.max_packets = 40;  // the server stops while the arm is energised
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  (void)run_ticks(b, 60, 0.8, s);
  srv.finish();
  const sim::LolaServerStats& st = srv.server.stats();
  DOUBLES_EQUAL(0.8, st.final_stiffness[static_cast<std::size_t>(idx("RElbowRoll"))], 1e-6);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("LShoulderPitch"))], 0);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("HeadYaw"))], 0);
  b.close();
}

TEST(LolaBackend, MissedPacketsDegradeThenFault) {
  const std::string path = socket_path("missed");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.faults.drop_from = 30;
  so.faults.drop_count = 0;  // LoLA goes silent
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  int degraded = 0;
  Status r = Status::ok;
  for (int i = 0; i < 60 && r != Status::fault; ++i) {
    r = b.read(s, Tick{clock.now_ns(), kLolaCycleNs});
    if (r == Status::degraded) ++degraded;
    JointCommand c{};
    for (std::size_t j = 0; j < 5; ++j) c.position_rad[j] = s.position_rad[j], c.stiffness[j] = 0.8;
    (void)b.write(c, Tick{clock.now_ns(), kLolaCycleNs});
  }
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(r));
  LONGS_EQUAL(2, degraded);  // missed_packets_fault = 3: two degraded, the third a fault
  const BackendReport rep = b.report();
  CHECK(rep.fault.find("3 LoLA packets missed in a row") != std::string::npos);
  b.close();
}

TEST(LolaBackend, ReconnectsWhenTheSocketGoesAway) {
  const std::string path = socket_path("reconnect");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.faults.disconnect_at = 25;
  so.faults.disconnect_down_s = 0.0;
  Server srv(so);
  MonotonicClock clock;
  LolaOptions o = options(path);
  o.missed_packets_fault = 5;
  LolaBackend b(o, clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  const Status r = run_ticks(b, 50, 0.8, s);
  CHECK(r != Status::fault);
  CHECK(b.deactivate().ok());
  srv.finish();
  LONGS_EQUAL(2, srv.server.stats().clients);
  bool counted = false;
  for (const auto& [k, v] : b.report().counters) counted = counted || (k == "reconnects" && v == 1);
  CHECK(counted);
}

TEST(LolaBackend, TemperatureStatusTwoIsCountedThreeIsAFaultNamingTheJoint) {
  const std::string path = socket_path("temp");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.faults.temperature.push_back({idx("RShoulderRoll"), 2, 20});
  so.faults.temperature.push_back({idx("RElbowRoll"), 3, 40});
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  const Status r = run_ticks(b, 60, 0.8, s);
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(r));
  const BackendReport rep = b.report();
  CHECK_TEXT(rep.fault.find("RElbowRoll reached status 3") != std::string::npos, rep.fault.c_str());
  CHECK(rep.fault.find("RShoulderRoll reached status 2") != std::string::npos);
  CHECK(b.deactivate().ok());
  srv.finish();
  DOUBLES_EQUAL(
      0.0, srv.server.stats().final_stiffness[static_cast<std::size_t>(idx("RShoulderPitch"))], 0);
}

TEST(LolaBackend, ATickWithoutWriteIsStillAnswered) {
  const std::string path = socket_path("covered");
  sim::LolaServerOptions so;
  so.socket_path = path;
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  for (int i = 0; i < 10; ++i) CHECK(b.read(s, Tick{clock.now_ns(), kLolaCycleNs}) == Status::ok);
  double covered = 0;
  for (const auto& [k, v] : b.report().counters) {
    if (k == "covered_ticks") covered = v;
  }
  DOUBLES_EQUAL(10, covered, 0);  // each read() answered the packet before it
  CHECK(b.deactivate().ok());
  srv.finish();
  CHECK(srv.server.stats().replies >= 10 + 10 + 10);  // the ramps' and the reads'
}

TEST(LolaBackend, NoAllocationPerTick) {
  const std::string path = socket_path("alloc");
  sim::LolaServerOptions so;
  so.socket_path = path;
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  (void)run_ticks(b, 5, 0.8, s);
  std::size_t n = 0;
  {
    test::AllocationCounter count;
    (void)run_ticks(b, 150, 0.7, s);
    n = count.count();
  }
  LONGS_EQUAL(0, n);
  CHECK(b.deactivate().ok());
}

TEST(LolaBackend, LostRepliesFollowTheLatePolicy) {
  // The simulator takes the replies to packets 30.. as not arrived: with the limp policy the
  // arm loses its stiffness although the backend keeps answering.
  const std::string path = socket_path("lost");
  sim::LolaServerOptions so;
  so.socket_path = path;
  so.late_policy = sim::LatePolicy::limp;
  so.faults.lose_from = 30;
  so.max_packets = 45;
  Server srv(so);
  MonotonicClock clock;
  LolaBackend b(options(path), clock);
  CHECK(b.configure().ok());
  CHECK(b.activate().ok());
  JointState s;
  (void)run_ticks(b, 40, 0.8, s);
  srv.finish();
  const sim::LolaServerStats& st = srv.server.stats();
  CHECK(st.lost >= 10);
  CHECK(st.late >= 10);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("RElbowRoll"))], 0);
  b.close();
}
