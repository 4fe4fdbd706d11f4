// The LoLA backend against LoLA's simulated server side (in this process, in its own thread,
// on the real clock: LoLA's 12 ms cycle): the lifecycle with both stiffness ramps, missed
// packets, a reconnect, temperature status, and zero allocations per tick.
#include <CppUTest/TestHarness.h>

#include <unistd.h>

#include <atomic>
#include <chrono>
#include <filesystem>
#include <functional>
#include <string>
#include <thread>

#include "hal/nao/test_arm.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/lola_backend.hpp"
#include "sketchbot/hal/nao/sim/lola_server.hpp"
#include "support/alloc_counter.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::nao;

namespace {

std::string socket_path(const char* tag) {
  return "/tmp/sketchbot-lola-" + std::string(tag) + "-" + std::to_string(::getpid());
}

// The server in its own thread for the test's lifetime.
struct Server {
  explicit Server(sim::LolaServerOptions o) : server(std::move(o)) {
    const auto r = server.open();
    CHECK_TEXT(r.ok(), r ? "" : r.error().c_str());
    // LoLA's side as on the robot where the test is root: SCHED_FIFO 60, above the backend's
    // cycle (the rig's thread, 50); the thread inherits it from here.
    test::FifoScope lola_priority(60);
    thread = std::thread([this] {
      server.run(stop);
      ended.store(true);
    });
  }
  ~Server() { finish(); }
  /// Ends the server once it has run 5 more ticks (60 ms of LoLA's time, at most 2 s of the
  /// clock's): a reply sent before finish() is applied at the server's next tick and reaches
  /// the servo after its delay, so the final stiffness is the last one commanded. Stopping at
  /// once raced that: under two CPU hogs a ramp-down's last reply (0) was not applied (0.08).
  void finish() {
    if (thread.joinable()) {
      const std::int64_t until = server.ticks_run() + 5;
      const auto give_up = std::chrono::steady_clock::now() + std::chrono::seconds(2);
      while (!ended.load() && server.ticks_run() < until &&
             std::chrono::steady_clock::now() < give_up) {
        std::this_thread::sleep_for(std::chrono::milliseconds(1));
      }
    }
    stop.store(true);
    if (thread.joinable()) thread.join();
  }
  sim::LolaServer server;
  std::atomic<bool> stop{false};
  std::atomic<bool> ended{false};  ///< run() returned (max_packets, a client that left)
  std::thread thread;
};

// What both sides saw, for a failing check: the server's counts and the backend's lines.
std::string both_sides(const sim::LolaServer& srv, const LolaBackend& b) {
  const sim::LolaServerStats& st = srv.stats();
  std::string s = "server: " + std::to_string(srv.ticks_run()) + " ticks, " +
                  std::to_string(st.packets) + " packets, " + std::to_string(st.replies) +
                  " replies, " + std::to_string(st.late) + " late, " + std::to_string(st.overruns) +
                  " overruns, " + std::to_string(st.maps) + " maps, " + std::to_string(st.ignored) +
                  " ignored, " + std::to_string(st.clients) + " clients";
  for (const std::string& line : b.report().lines) s += "\n" + line;
  return s;
}

LolaOptions options(const std::string& path) {
  LolaOptions o;
  o.socket_path = path;
  o.arm = test::nao_test_arm(0.12);  // 10-packet ramps
  o.missed_packets_fault = 3;
  o.connect_timeout_s = 2.0;
  return o;
}

int idx(const char* name) {
  return joint_index(name);
}

// Runs n ticks, commanding `q` for every joint at its stiffness; returns the worst status.
Status run_ticks(LolaBackend& b, int n, double q_elbow, JointState& s,
                 std::array<double, 5>* first = nullptr) {
  MonotonicClock clock;
  Status worst_status = Status::ok;
  // The other joints are held where the first read finds them: a target that followed the
  // measurement would let gravity walk the arm down (the simulated body has weight).
  std::array<double, 5> hold{};
  for (int i = 0; i < n; ++i) {
    const Status r = b.read(s);
    worst_status = worst(worst_status, r);
    if (r == Status::fault) break;
    if (i == 0) {
      std::copy_n(s.position_rad.begin(), 5, hold.begin());
      if (first) *first = hold;
    }
    JointCommand c{};
    for (std::size_t j = 0; j < 5; ++j) {
      c.position_rad[j] = hold[j];
      c.stiffness[j] = 0.8;
    }
    c.position_rad[3] = q_elbow;
    worst_status = worst(worst_status, b.write(c));
  }
  return worst_status;
}

// The server in its thread, and a backend on it, configured and activated.
struct Rig {
  explicit Rig(const char* tag, const std::function<void(sim::LolaServerOptions&)>& server = {},
               const std::function<void(LolaOptions&)>& backend = {})
      : path(socket_path(tag)),
        srv(server_options(path, server)),
        b(backend_options(path, backend), clock) {
    CHECK(b.configure().ok());
    const auto a = b.activate();
    CHECK_TEXT(a.ok(), a ? "" : a.error().c_str());
  }
  static sim::LolaServerOptions server_options(
      const std::string& path, const std::function<void(sim::LolaServerOptions&)>& edit) {
    sim::LolaServerOptions so;
    so.socket_path = path;
    if (edit) edit(so);
    return so;
  }
  static LolaOptions backend_options(const std::string& path,
                                     const std::function<void(LolaOptions&)>& edit) {
    LolaOptions o = options(path);
    if (edit) edit(o);
    return o;
  }
  [[nodiscard]] double counter(const std::string& name) const {
    for (const auto& [k, v] : b.report().counters) {
      if (k == name) return v;
    }
    return -1;
  }
  // The backend's cycle (this thread) as on the robot: SCHED_FIFO 50 where the test is root.
  test::FifoScope loop_priority{50};
  std::string path;
  Server srv;
  MonotonicClock clock;
  LolaBackend b;
  JointState s;
};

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
  const auto head = static_cast<std::size_t>(idx("HeadYaw"));
  Rig r(
      "life", [&](sim::LolaServerOptions& so) { so.plant.initial_rad[head] = 0.3; },
      [&](LolaOptions& o) { o.arm.other_stiffness[head] = 0.4; });  // hold the head
  // The real clock: on a loaded machine a packet may come late (degraded), never a fault.
  std::array<double, 5> first{};
  CHECK(run_ticks(r.b, 60, 0.9, r.s, &first) != Status::fault);
  DOUBLES_EQUAL(0.9, r.s.position_rad[3], 0.01);  // RElbowRoll got there (12-bit encoder)
  // RShoulderPitch held where it stood after the ramp (the limp arm sank a little before it:
  // the simulated body has weight), within the servo's sag.
  DOUBLES_EQUAL(first[0], r.s.position_rad[0], 0.03);
  CHECK(first[0] > 0.99);
  CHECK(first[0] < 1.2);
  CHECK(r.b.deactivate().ok());
  r.srv.finish();
  const sim::LolaServerStats& st = r.srv.server.stats();
  for (std::size_t k = 0; k < kJointCount; ++k) DOUBLES_EQUAL(0.0, st.final_stiffness[k], 0);
  DOUBLES_EQUAL(0.3, st.final_position[head], 0.01);
  CHECK(st.replies >= 60 + 10 + 10);
  LONGS_EQUAL(0, st.garbage);
  STRCMP_EQUAL("", r.b.report().fault.c_str());
}

TEST(LolaBackend, MidRunStiffnessIsTheTargetAndOthersAreLimp) {
  Rig r("mid", [](sim::LolaServerOptions& so) { so.max_packets = 40; });  // stops mid-run
  (void)run_ticks(r.b, 60, 0.8, r.s);
  r.srv.finish();
  const sim::LolaServerStats& st = r.srv.server.stats();
  DOUBLES_EQUAL(0.8, st.final_stiffness[static_cast<std::size_t>(idx("RElbowRoll"))], 1e-6);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("LShoulderPitch"))], 0);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("HeadYaw"))], 0);
  r.b.close();
}

TEST(LolaBackend, MissedPacketsDegradeThenFault) {
  Rig r("missed", [](sim::LolaServerOptions& so) {
    so.faults.drop.from = 30;
    so.faults.drop.count = 0;  // LoLA goes silent
  });
  // The real clock: on a loaded machine a packet before the silence may be late too, so what
  // is counted is the run of degraded reads that ends in the fault.
  int degraded = 0;
  Status st = Status::ok;
  for (int i = 0; i < 60 && st != Status::fault; ++i) {
    st = r.b.read(r.s);
    if (st == Status::degraded) ++degraded;
    if (st == Status::ok) degraded = 0;
    JointCommand c{};
    for (std::size_t j = 0; j < 5; ++j)
      c.position_rad[j] = r.s.position_rad[j], c.stiffness[j] = 0.8;
    (void)r.b.write(c);
  }
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(st));
  LONGS_EQUAL(2, degraded);  // missed_packets_fault = 3: two degraded, the third a fault
  CHECK(r.b.report().fault.find("3 LoLA packets missed in a row") != std::string::npos);
  r.b.close();
}

TEST(LolaBackend, ReconnectsWhenTheSocketGoesAway) {
  Rig r(
      "reconnect",
      [](sim::LolaServerOptions& so) {
        so.faults.disconnect_at = 25;
        so.faults.disconnect_down_s = 0.0;
      },
      [](LolaOptions& o) { o.missed_packets_fault = 5; });
  CHECK(run_ticks(r.b, 50, 0.8, r.s) != Status::fault);
  CHECK(r.b.deactivate().ok());
  r.srv.finish();
  LONGS_EQUAL(2, r.srv.server.stats().clients);
  DOUBLES_EQUAL(1, r.counter("reconnects"), 0);
}

TEST(LolaBackend, TemperatureStatusTwoIsCountedThreeIsAFaultNamingTheJoint) {
  Rig r("temp", [](sim::LolaServerOptions& so) {
    so.faults.temperature.push_back({idx("RShoulderRoll"), 2, 20});
    so.faults.temperature.push_back({idx("RElbowRoll"), 3, 40});
  });
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(run_ticks(r.b, 60, 0.8, r.s)));
  const BackendReport rep = r.b.report();
  CHECK_TEXT(rep.fault.find("RElbowRoll reached status 3") != std::string::npos, rep.fault.c_str());
  CHECK(rep.fault.find("RShoulderRoll reached status 2") != std::string::npos);
  CHECK(r.counter("very_hot_ticks") >= 1);
  CHECK(r.b.deactivate().ok());
  r.srv.finish();
  DOUBLES_EQUAL_TEXT(
      0.0, r.srv.server.stats().final_stiffness[static_cast<std::size_t>(idx("RShoulderPitch"))], 0,
      both_sides(r.srv.server, r.b).c_str());
}

// A stall at the end of the ramp-down (LoLA silent for 10 packets, 120 ms: as a CPU given to
// other work for a while would make it): the limp commands wait for packets to answer, and
// deactivate() ends only when LoLA reports the body limp. Before, the limp phase ran out during
// the silence and the body kept the ramp's stiffness (0.04-0.08 under two CPU hogs).
TEST(LolaBackend, DeactivateWaitsOutAStallUntilLolaReportsTheBodyLimp) {
  Rig r(
      "stall",
      [](sim::LolaServerOptions& so) {
        so.faults.drop.from = 36;  // ~11 to activate, 20 ticks, 10 of ramp: its last steps
        so.faults.drop.count = 10;
      },
      [](LolaOptions& o) { o.missed_packets_fault = 15; });
  CHECK(run_ticks(r.b, 20, 0.8, r.s) != Status::fault);
  const auto d = r.b.deactivate();
  CHECK_TEXT(d.ok(), d ? "" : d.error().c_str());
  r.srv.finish();
  const sim::LolaServerStats& st = r.srv.server.stats();
  LONGS_EQUAL(10, st.dropped);
  for (std::size_t k = 0; k < kJointCount; ++k) {
    DOUBLES_EQUAL_TEXT(0.0, st.final_stiffness[k], 0, both_sides(r.srv.server, r.b).c_str());
  }
  CHECK(r.counter("limp_packets") >= 3);
}

// LoLA that stops applying our replies (every reply from packet 30 on counts as not arrived:
// it holds the last command it took): the body never reports limp, and deactivate() says so,
// naming the stiffest joint, after a second.
TEST(LolaBackend, ABodyThatStaysStiffFailsDeactivateNamingTheJoint) {
  Rig r("stiff", [](sim::LolaServerOptions& so) {
    so.faults.lose.from = 30;
    so.faults.lose.count = 0;
  });
  CHECK(run_ticks(r.b, 20, 0.8, r.s) != Status::fault);
  const auto d = r.b.deactivate();
  CHECK_FALSE(d.ok());
  CHECK_TEXT(d.error().find("still reports R") != std::string::npos, d.error().c_str());
  CHECK_TEXT(d.error().find("at stiffness 0.8") != std::string::npos, d.error().c_str());
  r.srv.finish();
}

TEST(LolaBackend, ATickWithoutWriteIsStillAnswered) {
  Rig r("covered");
  // Each read() answers the packet the read before it got. On the real clock a loaded machine
  // can make a packet late (degraded, nothing owed after it), so the count follows the reads.
  int got = 0;
  for (int i = 0; i < 10; ++i) {
    const Status st = r.b.read(r.s);
    CHECK(st != Status::fault);
    if (st == Status::ok) ++got;
  }
  CHECK(got >= 5);  // the server is there
  const double covered = r.counter("covered_ticks");
  CHECK(covered >= got - 1 && covered <= 10);
  CHECK(r.b.deactivate().ok());
  r.srv.finish();
  CHECK(r.srv.server.stats().replies >= 10 + 10 + 10);  // the ramps' and the reads'
}

TEST(LolaBackend, NoAllocationPerTick) {
  // With everything compose() can do per tick: the gravity feedforward, the latency lead and
  // joint offsets; the server's thread (the body's dynamics and heat) counts too.
  Rig r("alloc", {}, [](LolaOptions& o) {
    o.arm.gravity_feedforward = true;
    o.arm.servo_gain_nm_rad = {13.29, 17.83, 15.47, 15.32, 4.075};
    o.arm.command_latency_s = 0.012;
    o.arm.offset_rad[1] = 0.01;
  });
  (void)run_ticks(r.b, 5, 0.8, r.s);
  std::size_t n = 0;
  {
    test::AllocationCounter count;  // the server thread's cycles count too
    (void)run_ticks(r.b, 150, 0.7, r.s);
    n = count.count();
  }
  LONGS_EQUAL(0, n);
  CHECK(r.b.deactivate().ok());
}

TEST(LolaBackend, LostRepliesFollowTheLatePolicy) {
  // The simulator takes the replies to packets 30.. as not arrived: with the limp policy the
  // arm loses its stiffness although the backend keeps answering.
  Rig r("lost", [](sim::LolaServerOptions& so) {
    so.late_policy = sim::LatePolicy::limp;
    so.faults.lose.from = 30;
    so.max_packets = 45;
  });
  (void)run_ticks(r.b, 40, 0.8, r.s);
  r.srv.finish();
  const sim::LolaServerStats& st = r.srv.server.stats();
  CHECK(st.lost >= 10);
  CHECK(st.late >= 10);
  DOUBLES_EQUAL(0.0, st.final_stiffness[static_cast<std::size_t>(idx("RElbowRoll"))], 0);
  r.b.close();
}

TEST(LolaBackend, AMissedTickGivesTheLastMeasurementNotTheCallersState) {
  // The first packets after activate are not sent: the caller's fresh (all-zero) state must
  // come back holding the arm's last measured pose, or a controller would plan from zeros.
  // On the real clock a loaded machine can make this thread late enough that a later packet is
  // already waiting, so the gap is four packets long and the first missed read is the one checked.
  Rig r(
      "first-missed",
      [](sim::LolaServerOptions& so) {
        so.faults.drop.from = 11;  // the first packet and the 10-packet ramp went through
        so.faults.drop.count = 4;
      },
      [](LolaOptions& o) { o.missed_packets_fault = 6; });
  JointState fresh{};
  Status st = Status::ok;
  for (int i = 0; i < 4 && st == Status::ok; ++i) {
    fresh = JointState{};
    st = r.b.read(fresh);
  }
  LONGS_EQUAL(static_cast<int>(Status::degraded), static_cast<int>(st));
  DOUBLES_EQUAL(1.0, fresh.position_rad[0], 0.01);  // RShoulderPitch of the seated pose
  DOUBLES_EQUAL(0.8, fresh.position_rad[3], 0.01);  // RElbowRoll
  CHECK(fresh.stamp_ns > 0);
  CHECK(r.b.deactivate().ok());
}

TEST(LolaBackend, AClientThatStoppedReadingMeetsSilenceNotAnEofAndFaults) {
  // LoLA ignores a client whose socket filled up, leaving the socket open and silent. The
  // backend must notice the silence (missed packets) rather than wait for an EOF.
  Rig r("deaf");
  CHECK(run_ticks(r.b, 10, 0.8, r.s) != Status::fault);
  std::this_thread::sleep_for(std::chrono::seconds(4));  // ~330 packets: the socket fills
  Status st = Status::ok;
  int reads = 0;
  while (st != Status::fault && reads < 400) {
    st = r.b.read(r.s);
    ++reads;
  }
  LONGS_EQUAL(static_cast<int>(Status::fault), static_cast<int>(st));
  CHECK(r.b.report().fault.find("LoLA packets missed in a row") != std::string::npos);
  CHECK(r.counter("disconnects") == 0);  // no EOF came
  r.b.close();
  r.srv.finish();
  const sim::LolaServerStats& ss = r.srv.server.stats();
  CHECK(ss.ignored >= 1);
  LONGS_EQUAL(1, ss.clients);
}

TEST_GROUP(NaoArm){};

TEST(NaoArm, JointOffsetsComeOffTheMeasurementAndOntoTheCommand) {
  NaoArmOptions o = test::nao_test_arm(0.1);
  o.offset_rad[0] = 0.05;  // RShoulderPitch's encoder reads 0.05 rad high
  NaoArm arm(o);
  CHECK(arm.configure().ok());
  BodyState body{};
  const auto pitch = static_cast<std::size_t>(idx("RShoulderPitch"));
  body.position[pitch] = 1.0f;
  JointState s{};
  arm.measure(body, 0.0, s);
  DOUBLES_EQUAL(0.95, s.position_rad[0], 1e-6);
  JointCommand c{};
  c.position_rad[0] = 0.5;
  c.stiffness[0] = 0.8;
  BodyCommand out{};
  CHECK(arm.compose(c, 1.0, body, out));
  DOUBLES_EQUAL(0.55, out.position[pitch], 1e-6);
}

TEST(NaoArm, GravityFeedforwardRaisesALoadedTarget) {
  NaoArmOptions o = test::nao_test_arm(0.1);
  o.gravity_feedforward = true;
  o.servo_gain_nm_rad = {13.29, 17.83, 15.47, 15.32, 4.075};
  NaoArm arm(o);
  CHECK(arm.configure().ok());
  BodyState body{};
  JointCommand c{};
  for (std::size_t i = 0; i < 5; ++i) c.stiffness[i] = 0.8;
  c.position_rad[3] = 0.0349;  // straight forward, horizontal: the shoulder carries ~0.55 N·m
  BodyCommand out{};
  CHECK(arm.compose(c, 1.0, body, out));
  const std::array<double, kArmChain> q = {0, 0, 0, 0.0349, 0};
  const double tau = right_arm_gravity_nm(q, o.pen_mass_kg, o.tool_m)[0];
  CHECK(tau > 0.5);
  // Aimed above the line by the sag the servo would leave: −τ/gain.
  DOUBLES_EQUAL(-tau / 13.29, out.position[static_cast<std::size_t>(idx("RShoulderPitch"))], 1e-6);
}

TEST(NaoArm, FrictionMovesAMovingTargetAheadByFrictionOverGain) {
  NaoArmOptions o = test::nao_test_arm(0.1);
  o.gravity_feedforward = true;
  o.servo_gain_nm_rad = {13.29, 17.83, 15.47, 15.32, 4.075};
  o.friction_nm = {0.03, 0.026, 0, 0.035, 0};
  NaoArm arm(o);
  CHECK(arm.configure().ok());
  BodyState body{};
  JointCommand c{};
  for (std::size_t i = 0; i < 5; ++i) c.stiffness[i] = 0.8;
  c.position_rad[3] = 0.0349;
  const std::size_t pitch = static_cast<std::size_t>(idx("RShoulderPitch"));
  const std::array<double, kArmChain> q = {0, 0, 0, 0.0349, 0};
  const double tau = right_arm_gravity_nm(q, o.pen_mass_kg, o.tool_m)[0];
  BodyCommand out{};
  // Moving up fast: the whole friction ahead; at a tenth of the blend speed, a tenth of it;
  // down: behind; at rest: none.
  for (const auto& [v, share] :
       {std::pair{1.0, 1.0}, std::pair{0.002, 0.1}, std::pair{-1.0, -1.0}, std::pair{0.0, 0.0}}) {
    c.velocity_rad_s[0] = v;
    CHECK(arm.compose(c, 1.0, body, out));
    DOUBLES_EQUAL((share * 0.03 - tau) / 13.29, out.position[pitch], 1e-6);
  }
}
