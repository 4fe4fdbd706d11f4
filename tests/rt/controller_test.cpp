// The controller and its supervisor on the loopback backend (virtual clock): drawing, and
// every stop ending in its safe state (pen lifted when it was down, held, stiffness off).
#include <CppUTest/TestHarness.h>

#include <atomic>
#include <cmath>
#include <memory>
#include <numbers>

#include "rt/controller_fixtures.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;
using namespace sketchbot::rt;

namespace {

struct Rig {
  hal::backends::Setup setup = test::loopback_setup();
  config::RobotConfig& cfg = setup.robot;
  hal::VirtualClock clock;
  std::unique_ptr<hal::Backend> backend;
  std::unique_ptr<PathGeometry> g;
  std::unique_ptr<TimedPath> path;
  std::unique_ptr<ControllerModel> model;
  std::unique_ptr<Controller> ctl;
  core::SpscRing<LogRecord> ring{1 << 15};
  LoopTiming timing;
  std::atomic<bool> stop{false};
  std::vector<LogRecord> records;
  Result<> deactivated;

  explicit Rig(const Plan& plan = test::squares(1)) { build(plan); }
  void build(const Plan& plan) {
    g = std::make_unique<PathGeometry>(*path_geometry(cfg));
    model = std::make_unique<ControllerModel>(test::controller_model(cfg));
    path = std::make_unique<TimedPath>(*TimedPath::build(plan, cfg.motion, *g));
    backend = *hal::backends::make_backend(setup, clock);
    if (!backend->configure().ok() || !backend->activate().ok()) FAIL("backend start-up");
    hal::JointState s;
    (void)backend->read(s);
    ctl = std::make_unique<Controller>(*model, *g, *path, backend->command_interface());
    const Result<> r = ctl->start(s);
    if (!r.ok()) FAIL(r.error().c_str());
  }
  hal::mit::sim::ActuatorSimulator& sim() {
    return static_cast<hal::loopback::LoopbackBackend&>(*backend).simulator();
  }
  LoopResult run(std::uint64_t max_cycles = 0) {
    LoopOptions o;
    o.max_cycles = max_cycles;
    const LoopResult r = run_loop(o, *backend, clock, *ctl, timing, &ring, stop);
    LogRecord rec;
    while (ring.pop(rec)) records.push_back(rec);
    // What sketchd does after every run: stiffness off (a silent actuator cannot confirm).
    deactivated = backend->deactivate();
    return r;
  }
  bool all_motors_off() {
    for (std::size_t i = 0; i < sim().joint_count(); ++i) {
      if (sim().motor_mode(i)) return false;
    }
    return true;
  }
  bool saw(Phase p) const {
    for (const LogRecord& r : records) {
      if (r.phase == p) return true;
    }
    return false;
  }
};

}  // namespace

TEST_GROUP(Controller){};

TEST(Controller, DrawsTheSquareWithinHalfAMillimetre) {
  Rig rig;
  rig.run();
  CHECK(rig.ctl->reason() == StopReason::done);
  LONGS_EQUAL(0, exit_code(rig.ctl->reason()));
  double sum = 0;
  int n = 0;
  for (const LogRecord& r : rig.records) {
    if (r.pen_down == 0) continue;
    double sq = 0;
    for (int k = 0; k < 3; ++k) sq += std::pow(r.p_ref_m[k] - r.p_meas_m[k], 2);
    sum += sq;
    ++n;
  }
  CHECK(n > 500);
  const double rms = std::sqrt(sum / n);
  CHECK_TEXT(rms < 0.5e-3, std::to_string(rms).c_str());
  CHECK(rig.saw(Phase::approach) && rig.saw(Phase::draw) && rig.saw(Phase::ret));
  CHECK(rig.all_motors_off());
}

TEST(Controller, ASignalWhileDrawingLiftsThePenHoldsAndStops) {
  Rig rig;
  // Stop in the middle of the first stroke, pen down.
  const std::uint64_t at = 400;
  rig.run(at);
  CHECK(rig.ctl->reason() == StopReason::signal);
  LONGS_EQUAL(3, exit_code(rig.ctl->reason()));
  CHECK(rig.records[at - 1].pen_down == 1);
  double z0 = 0, z1 = 0;
  bool lifted = false;
  for (const LogRecord& r : rig.records) {
    if (r.phase == Phase::stop_lift && z0 == 0) z0 = r.p_ref_m[2] + 1e-12;
    if (r.phase == Phase::stop_hold) {
      z1 = r.p_ref_m[2];
      lifted = true;
    }
  }
  CHECK(lifted);
  DOUBLES_EQUAL(rig.cfg.table.pen_up_lift_m, z1 - rig.cfg.table.drawing_height_m, 1e-6);
  CHECK(z0 < z1);
  // The stop took lift + hold time, not more.
  const double stop_s = rig.cfg.safety.stop_lift_s + rig.cfg.safety.stop_hold_s;
  DOUBLES_EQUAL(at * 0.01 + stop_s, rig.records.back().t_s, 0.03);
  CHECK(rig.all_motors_off());
}

TEST(Controller, AStuckEncoderTripsTheTrackingBound) {
  Rig rig;
  rig.sim().inject(hal::mit::sim::Fault{hal::mit::sim::FaultKind::stuck_encoder, 0, {50, 0}, 0});
  rig.run();
  CHECK(rig.ctl->reason() == StopReason::tracking_error);
  LONGS_EQUAL(8, exit_code(rig.ctl->reason()));
  LONGS_EQUAL(0, rig.ctl->fault_joint());
  STRCMP_EQUAL("tracking error (RShoulderPitch)", rig.ctl->describe().c_str());
  CHECK(rig.saw(Phase::stop_hold));
  CHECK(rig.all_motors_off());
}

// Drives the controller cycle by cycle on the rig's backend; `tamper` may change the state
// the controller sees. Returns the cycle in which step() returned false (or -1).
template <class Tamper>
int drive(Rig& rig, int cycles, Tamper tamper) {
  hal::JointState s;
  hal::JointCommand cmd;
  LogRecord rec;
  for (int k = 0; k < cycles; ++k) {
    const hal::Status st = rig.backend->read(s);
    bool stop = false;
    tamper(k, s, stop);
    const bool more = rig.ctl->step({k * 0.01, 0.01, 0, st, stop, false}, s, cmd, rec);
    (void)rig.backend->write(cmd);
    rig.records.push_back(rec);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 10'000'000);
    if (!more) return k;
  }
  return -1;
}

TEST(Controller, ANewFaultDuringAControlledStopGoesLimpAtOnce) {
  // A signal at cycle 400 starts the stop (lift 0.5 s + hold 0.5 s); at 420, in the lift, the
  // elbow's measurement jumps 0.3 rad (beyond the tracking bound): finished in that cycle.
  Rig rig;
  const int end = drive(rig, 2000, [](int k, hal::JointState& s, bool& stop) {
    stop = k >= 400;
    if (k >= 420) s.position_rad[2] += 0.3;
  });
  LONGS_EQUAL(420, end);
  CHECK(rig.records[419].phase == Phase::stop_lift);
  CHECK(rig.ctl->reason() == StopReason::tracking_error);
  LONGS_EQUAL(8, exit_code(rig.ctl->reason()));
  STRCMP_EQUAL(
      "tracking error (RElbowYaw) during the controlled stop for stopped by a signal, so it went "
      "limp at once",
      rig.ctl->describe().c_str());
}

TEST(Controller, TheFaultThatStartedTheStopStillPresentLetsTheStopFinish) {
  // A tracking error on the shoulder from cycle 400 on: the stop runs its lift and hold (about
  // 100 cycles), it does not escalate on its own cause.
  Rig rig;
  const int end = drive(rig, 2000, [](int k, hal::JointState& s, bool&) {
    if (k >= 400) s.position_rad[0] += 0.3;
  });
  CHECK(rig.ctl->reason() == StopReason::tracking_error);
  CHECK_TEXT(end >= 400 + 95 && end <= 400 + 105, std::to_string(end).c_str());
  STRCMP_EQUAL("tracking error (RShoulderPitch)", rig.ctl->describe().c_str());
}

TEST(Controller, AJointLimitDuringATrackingStopEscalates) {
  Rig rig;
  const double beyond = rig.cfg.joints[0].max_rad + 0.5;
  const int end = drive(rig, 2000, [&](int k, hal::JointState& s, bool&) {
    if (k >= 400) s.position_rad[1] += 0.3;  // tracking error on the shoulder roll
    if (k >= 430) s.position_rad[0] = beyond;
  });
  LONGS_EQUAL(430, end);
  CHECK(rig.ctl->reason() == StopReason::joint_limit);
  LONGS_EQUAL(7, exit_code(rig.ctl->reason()));
}

TEST(Controller, AFaultInTheFinalHoldAfterTheReturnEscalatesToo) {
  // The drawing is done and the arm holds 0.2 s before finishing: a tracking error there
  // finishes at once and is the exit code, not "done".
  Rig rig;
  int hold_start = -1;
  const int end = drive(rig, 100000, [&](int k, hal::JointState& s, bool&) {
    if (hold_start < 0 && rig.ctl->phase() == Phase::stop_hold) hold_start = k;
    if (hold_start >= 0 && k >= hold_start + 5) s.position_rad[2] += 0.3;
  });
  CHECK(hold_start > 0);
  LONGS_EQUAL(hold_start + 5, end);
  CHECK(rig.ctl->reason() == StopReason::tracking_error);
  STRCMP_EQUAL("tracking error (RElbowYaw)", rig.ctl->describe().c_str());
}

TEST(Controller, ASilentActuatorIsAFeedbackTimeoutOrABackendFault) {
  {
    // The defaults: the supervisor's 3 degraded cycles come before the backend's 5 silent ones.
    Rig rig;
    rig.sim().inject(hal::mit::sim::Fault{hal::mit::sim::FaultKind::silent, 3, {100, 0}, 0});
    rig.run();
    CHECK(rig.ctl->reason() == StopReason::feedback_timeout);
    LONGS_EQUAL(5, exit_code(rig.ctl->reason()));
    STRCMP_EQUAL("feedback timeout (RElbowRoll)", rig.ctl->describe().c_str());
    CHECK(!rig.saw(Phase::stop_lift));     // no control through a silent joint: straight to off
    CHECK(rig.all_motors_off() == false);  // the silent one cannot hear 'exit motor mode'
    CHECK(!rig.deactivated);
    STRCMP_CONTAINS("no reply to 'exit motor mode'", rig.deactivated.error().c_str());
  }
  {
    // A supervisor set later than the backend (the loader refuses this): the backend's fault.
    Rig rig;
    rig.cfg.safety.feedback_timeout_cycles = 8;
    rig.build(test::squares(1));
    rig.sim().inject(hal::mit::sim::Fault{hal::mit::sim::FaultKind::silent, 3, {100, 0}, 0});
    rig.run();
    CHECK(rig.ctl->reason() == StopReason::backend_fault);
    LONGS_EQUAL(4, exit_code(rig.ctl->reason()));
  }
}

TEST(Controller, ANanReplyIsABackendFaultAndStopsAtOnce) {
  Rig rig;
  rig.sim().inject(hal::mit::sim::Fault{hal::mit::sim::FaultKind::nan, 1, {80, 0}, 0});
  const LoopResult r = rig.run();
  CHECK(rig.ctl->reason() == StopReason::backend_fault);
  CHECK(r.cycles < 90);
  CHECK(rig.all_motors_off());
}

TEST(Controller, NonFiniteMeasurementsJointLimitsAndOverrunsAreEachCaught) {
  Rig rig;
  hal::JointState s;
  hal::JointCommand cmd;
  LogRecord rec;
  hal::Backend& be = *rig.backend;
  (void)be.read(s);
  // A NaN measurement: finish at once, limp command.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    hal::JointState bad = s;
    bad.velocity_rad_s[2] = std::nan("");
    CHECK(!c.step({0, 0.01, 0, hal::Status::ok, false, false}, bad, cmd, rec));
    CHECK(c.reason() == StopReason::non_finite);
    LONGS_EQUAL(6, exit_code(c.reason()));
    DOUBLES_EQUAL(0, cmd.effort_nm[0] + cmd.kp[0] + cmd.kd[0], 0);
  }
  // A joint beyond its limit (and margin): controlled stop.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    hal::JointState bad = s;
    bad.position_rad[3] = rig.cfg.joints[3].max_rad + 0.05;
    CHECK(c.step({0, 0.01, 0, hal::Status::ok, false, false}, bad, cmd, rec));
    CHECK(c.reason() == StopReason::joint_limit);
    LONGS_EQUAL(3, c.fault_joint());
    LONGS_EQUAL(7, exit_code(c.reason()));
    int k = 1;
    while (c.step({0.01 * k, 0.01, 0, hal::Status::ok, false, false}, s, cmd, rec) && k < 1000) ++k;
    CHECK(c.phase() == Phase::finished);
  }
  // The loop's overrun escalation.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    c.step({0, 0.01, 0, hal::Status::ok, false, true}, s, cmd, rec);
    CHECK(c.reason() == StopReason::overrun);
    LONGS_EQUAL(9, exit_code(c.reason()));
  }
  // An old measurement, though the backend says ok: a feedback timeout, at once.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    hal::JointState old = s;
    old.stamp_ns = 1'000'000'000;
    CHECK(c.step({0, 0.01, 1'030'000'000, hal::Status::ok, false, false}, old, cmd, rec));
    CHECK(!c.step({0.01, 0.01, 1'050'000'000, hal::Status::ok, false, false}, old, cmd, rec));
    CHECK(c.reason() == StopReason::feedback_timeout);
    LONGS_EQUAL(5, exit_code(c.reason()));
    STRCMP_EQUAL("feedback timeout: the measurement was 50.0 ms old (at most 40.0 ms)",
                 c.describe().c_str());
  }
  // Degraded feedback names the joint the backend marks stale.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    hal::JointState stale = s;
    stale.stale_joints = 1u << 2;
    CHECK(c.step({0, 0.01, 0, hal::Status::degraded, false, false}, stale, cmd, rec));
    CHECK(c.step({0.01, 0.01, 0, hal::Status::degraded, false, false}, stale, cmd, rec));
    CHECK(!c.step({0.02, 0.01, 0, hal::Status::degraded, false, false}, stale, cmd, rec));
    STRCMP_EQUAL("feedback timeout (RElbowYaw)", c.describe().c_str());
  }
  // A backend fault: finish at once.
  {
    Controller c(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
    CHECK(c.start(s).ok());
    CHECK(!c.step({0, 0.01, 0, hal::Status::fault, false, false}, s, cmd, rec));
    CHECK(c.reason() == StopReason::backend_fault);
  }
  CHECK(rig.backend->deactivate().ok());
}

TEST(Controller, PositionBackendsGetTheCorrectionOnTopOfTheReference) {
  Rig rig;
  hal::JointState s;
  (void)rig.backend->read(s);
  ControllerModel plain = *rig.model;
  plain.feedforward = {};  // the PID's law alone (the lead: FeedforwardLeads...)
  Controller c(plain, *rig.g, *rig.path, hal::CommandInterface::position);
  CHECK(c.start(s).ok());
  hal::JointCommand cmd;
  LogRecord rec;
  CHECK(c.step({0, 0.01, 0, hal::Status::ok, false, false}, s, cmd, rec));  // anchors: no error
  DOUBLES_EQUAL(s.position_rad[0], cmd.position_rad[0], 1e-12);
  hal::JointState off = s;
  off.position_rad[0] -= 0.01;  // 10 mrad behind
  CHECK(c.step({0.01, 0.01, 0, hal::Status::ok, false, false}, off, cmd, rec));
  const config::PidGains& pid = rig.cfg.joints[0].pid;
  const double e = rec.q_ref[0] - off.position_rad[0];
  CHECK(e > 0.009);
  // reference + kp·e + ki·e·dt (the integral's first step; the anchoring step added nothing)
  DOUBLES_EQUAL(rec.q_ref[0] + pid.kp * e + pid.ki * e * 0.01, cmd.position_rad[0], 1e-9);
  DOUBLES_EQUAL(0, cmd.kp[0], 0);
  DOUBLES_EQUAL(1.0, cmd.stiffness[0], 0);  // position servos hold at full stiffness
  CHECK(rig.backend->deactivate().ok());
}

namespace {

// Drives the rig to its end with a pause wanted from `on` for `cycles` cycles (on < 0: never)
// and a stop asked for at `stop_at` (< 0: never). `on` counts from the first pen-down cycle.
struct Paused {
  int first_down = -1, end = -1;
};
Paused drive_with_pause(Rig& rig, int on, int cycles, int stop_at = -1) {
  hal::JointState s;
  hal::JointCommand cmd;
  LogRecord rec;
  Paused p;
  for (int k = 0; k < 20000; ++k) {
    const hal::Status st = rig.backend->read(s);
    CycleInput in{k * 0.01, 0.01, 0, st, stop_at >= 0 && k >= stop_at, false, false};
    if (p.first_down >= 0 && on >= 0) {
      const int since = k - p.first_down;
      in.pause_requested = since >= on && since < on + cycles;
    }
    const bool more = rig.ctl->step(in, s, cmd, rec);
    if (p.first_down < 0 && rec.pen_down != 0) p.first_down = k;
    (void)rig.backend->write(cmd);
    rig.records.push_back(rec);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 10'000'000);
    if (!more) {
      p.end = k;
      break;
    }
  }
  (void)rig.backend->deactivate();
  return p;
}

// The reference's pen-down points, in order.
std::vector<Eigen::Vector3d> pen_down_refs(const std::vector<LogRecord>& rows) {
  std::vector<Eigen::Vector3d> out;
  for (const LogRecord& r : rows) {
    if (r.pen_down != 0) out.emplace_back(r.p_ref_m[0], r.p_ref_m[1], r.p_ref_m[2]);
  }
  return out;
}

}  // namespace

namespace {
double pen_down_rms_m(const std::vector<LogRecord>& records, double* max = nullptr) {
  double sum = 0, worst = 0;
  int n = 0;
  for (const LogRecord& r : records) {
    if (r.pen_down == 0) continue;
    double sq = 0;
    for (int k = 0; k < 3; ++k) sq += std::pow(r.p_ref_m[k] - r.p_meas_m[k], 2);
    sum += sq;
    worst = std::max(worst, std::sqrt(sq));
    ++n;
  }
  if (max) *max = worst;
  return n > 0 ? std::sqrt(sum / n) : NAN;
}
}  // namespace

TEST(Controller, FeedforwardLeadsTheCommandAndAddsTheModelsTorque) {
  // Two controllers on the same measurements, one with every term off: their commands differ
  // by the lead (position: q̇·lead + q̈·lead²/2; velocity: q̈·lead) and the model's torque.
  Rig rig;
  hal::JointState s;
  (void)rig.backend->read(s);
  ControllerModel off = *rig.model;
  off.feedforward = {};
  Controller with(*rig.model, *rig.g, *rig.path, hal::CommandInterface::effort);
  Controller without(off, *rig.g, *rig.path, hal::CommandInterface::effort);
  CHECK(with.start(s).ok());
  CHECK(without.start(s).ok());
  const config::FeedforwardConfig& ff = rig.model->feedforward;
  CHECK(ff.lead_s > 0 && ff.inertia > 0 && ff.friction > 0 && ff.gravity > 0);
  hal::JointCommand a, b;
  LogRecord ra, rb;
  bool moved = false;
  for (int k = 0; k < 60; ++k) {  // the approach: the cosine move from where the arm stands
    const CycleInput in{0.01 * k, 0.01, 0, hal::Status::ok, false, false};
    CHECK(with.step(in, s, a, ra));
    CHECK(without.step(in, s, b, rb));
    for (std::size_t i = 0; i < rig.cfg.joints.size(); ++i) {
      DOUBLES_EQUAL(ra.q_ref[i], rb.q_ref[i], 0);  // the same reference, logged as it is
      const double qd = b.velocity_rad_s[i], dq = a.position_rad[i] - b.position_rad[i];
      const double qdd = (a.velocity_rad_s[i] - qd) / ff.lead_s;
      DOUBLES_EQUAL(qd * ff.lead_s + 0.5 * qdd * ff.lead_s * ff.lead_s, dq, 1e-12);
      const config::JointConfig::Model& m = rig.model->joints[i].model;
      const double v = a.velocity_rad_s[i] / ff.coulomb_blend_rad_s;
      const double tau = m.inertia_kg_m2 * qdd + m.viscous_nm_s_rad * a.velocity_rad_s[i] +
                         m.coulomb_nm * std::clamp(v, -1.0, 1.0) +
                         m.gravity_nm * std::sin(a.position_rad[i] - m.gravity_zero_rad);
      DOUBLES_EQUAL(b.effort_nm[i] + tau, a.effort_nm[i], 1e-9);
      moved = moved || std::abs(qd) > 0.05;
    }
  }
  CHECK(moved);
}

TEST(Controller, FeedforwardTracksTheSquareCloser) {
  // The loopback arm, whose joints' models are the simulator's: the square with every term
  // on tracks within 0.2 mm RMS and three quarters of the same run with every term off (0.17
  // against 0.26 mm measured; the encoders' floor is about 0.15 mm), its worst point within
  // 0.6 mm.
  Rig on;
  on.run();
  CHECK(on.ctl->reason() == StopReason::done);
  Rig off;
  off.cfg.feedforward = {};
  off.build(test::squares(1));
  off.run();
  CHECK(off.ctl->reason() == StopReason::done);
  double max_on = 0;
  const double rms_on = pen_down_rms_m(on.records, &max_on), rms_off = pen_down_rms_m(off.records);
  const std::string figures = std::to_string(rms_on * 1e3) + " mm against " +
                              std::to_string(rms_off * 1e3) + " mm, max " +
                              std::to_string(max_on * 1e3) + " mm";
  CHECK_TEXT(rms_on < 0.75 * rms_off, figures.c_str());
  CHECK_TEXT(rms_on < 0.2e-3, figures.c_str());
  CHECK_TEXT(max_on < 0.6e-3, figures.c_str());
}

TEST(Controller, APauseLiftsThePenHoldsAndGoesOnWhereItLeftOff) {
  Rig plain;
  drive_with_pause(plain, -1, 0);
  Rig rig;
  // 2 s into the square, a pause of 3 s (lift 0.5 s, hold, lower 0.5 s).
  const Paused p = drive_with_pause(rig, 200, 300);
  CHECK(p.end > 0);
  CHECK(rig.ctl->reason() == StopReason::done);
  CHECK(rig.saw(Phase::pause));
  // During the pause the pen rises one lift above where it paused, and comes back down there.
  double z_paper = 0, z_top = -1;
  Eigen::Vector3d at_pause = Eigen::Vector3d::Zero();
  bool before = true;
  for (std::size_t k = 1; k < rig.records.size(); ++k) {
    const LogRecord& r = rig.records[k];
    if (r.phase != Phase::pause) continue;
    if (before) {
      const LogRecord& last = rig.records[k - 1];
      CHECK(last.pen_down == 1);
      at_pause = {last.p_ref_m[0], last.p_ref_m[1], last.p_ref_m[2]};
      z_paper = last.p_ref_m[2];
      before = false;
    }
    CHECK(r.pen_down == 0);
    DOUBLES_EQUAL(at_pause.x(), r.p_ref_m[0], 1e-9);  // straight up and down
    DOUBLES_EQUAL(at_pause.y(), r.p_ref_m[1], 1e-9);
    z_top = std::max(z_top, r.p_ref_m[2]);
  }
  DOUBLES_EQUAL(z_paper + rig.cfg.table.pen_up_lift_m, z_top, 1e-9);
  // The pen-down reference runs on as if never paused: the same line (as long, every point on
  // the plain run's), no gap, no step longer than one cycle at the draw speed. The ramps into
  // and out of the pause sample it more densely.
  const auto a = pen_down_refs(plain.records), b = pen_down_refs(rig.records);
  auto length = [](const std::vector<Eigen::Vector3d>& v) {
    double l = 0;
    for (std::size_t k = 1; k < v.size(); ++k) {
      if ((v[k] - v[k - 1]).norm() < 2e-3) l += (v[k] - v[k - 1]).norm();
    }
    return l;
  };
  // Measured (virtual clock, the same every run): 0.6 µm longer, points at most 2.5 µm off the
  // unpaused samples' polyline (the sag of its 0.2 mm chords on the corners' blend arcs).
  DOUBLES_EQUAL(length(a), length(b), 10e-6);
  double worst = 0, off = 0;
  for (std::size_t k = 1; k < b.size(); ++k) {
    if ((b[k] - b[k - 1]).norm() < 2e-3) worst = std::max(worst, (b[k] - b[k - 1]).norm());
    double near = 1e9;
    for (std::size_t j = 1; j < a.size(); ++j) {
      const Eigen::Vector3d d = a[j] - a[j - 1];
      const double u =
          std::clamp((b[k] - a[j - 1]).dot(d) / std::max(d.squaredNorm(), 1e-30), 0.0, 1.0);
      near = std::min(near, (a[j - 1] + u * d - b[k]).norm());
    }
    off = std::max(off, near);
  }
  UT_PRINT(("pause: pen-down line " + std::to_string((length(b) - length(a)) * 1e6) +
            " µm longer than unpaused, points at most " + std::to_string(off * 1e6) + " µm off it")
               .c_str());
  CHECK_TEXT(worst <= 0.25e-3, std::to_string(worst).c_str());  // ≤ one cycle at 20 mm/s
  CHECK_TEXT(off <= 5e-6, std::to_string(off).c_str());
  const Progress pr = rig.ctl->progress();
  CHECK(pr.finished);
  LONGS_EQUAL(rig.path->stroke_count(), pr.completed);
  LONGS_EQUAL(1, pr.pauses);
  // Wanted for 3 s, then lowered over 0.5 s: the drawing ends 3.5 s later, the ramps' lost
  // path time included (each loses half its length).
  DOUBLES_EQUAL(3.0 + 0.5, pr.paused_s, 0.05);
  DOUBLES_EQUAL(static_cast<double>(plain.records.size()) + 350,
                static_cast<double>(rig.records.size()), 3);
}

namespace {

// The reference's velocity and acceleration per cycle (central differences of p_ref).
struct Motion {
  double max_accel_xy = 0;  // m/s², over the rows [from, to): along the paper
  double max_accel_z = 0;   // and up
  double landing_v = 1e9;   // the pen's speed on the last row of the pause's lowering
  double max_lift_v = 0;    // the fastest z speed in the pause
};
Motion reference_motion(const std::vector<LogRecord>& rows, std::size_t from, std::size_t to) {
  Motion m;
  auto p = [&](std::size_t k) {
    return Eigen::Vector3d(rows[k].p_ref_m[0], rows[k].p_ref_m[1], rows[k].p_ref_m[2]);
  };
  for (std::size_t k = std::max<std::size_t>(from, 1); k + 1 < std::min(to, rows.size()); ++k) {
    const Eigen::Vector3d a = (p(k + 1) - 2 * p(k) + p(k - 1)) / (0.01 * 0.01);
    m.max_accel_xy = std::max(m.max_accel_xy, std::hypot(a.x(), a.y()));
    m.max_accel_z = std::max(m.max_accel_z, std::abs(a.z()));
    if (rows[k].phase == Phase::pause) {
      m.max_lift_v = std::max(m.max_lift_v, std::abs(p(k + 1).z() - p(k).z()) / 0.01);
      if (rows[k + 1].phase == Phase::draw) m.landing_v = (p(k) - p(k - 1)).norm() / 0.01;
    }
  }
  return m;
}

}  // namespace

TEST(Controller, APauseSlowsToRestAlongThePathAndLandsTheUnderDrawAcceleration) {
  // Today's motion limits: draw 0.02 m/s at 0.2 m/s², travel 0.05 m/s at 0.4 m/s². The pause
  // comes mid-edge (straight: the path's own acceleration is 0 there), so every change of the
  // reference's velocity from a second before it to a second after it is the pause's doing.
  Rig rig;
  const Paused p = drive_with_pause(rig, 100, 300);  // 1 s, 20 mm into the square's first edge
  CHECK(p.end > 0);
  std::size_t first = 0, last = 0;
  for (std::size_t k = 0; k < rig.records.size(); ++k) {
    if (rig.records[k].phase != Phase::pause) continue;
    if (first == 0) first = k;
    last = k;
  }
  CHECK(first > 100 && last > first);
  const Motion m = reference_motion(rig.records, first - 100, last + 100);
  // Before: the pen stopped from 20 mm/s in one cycle (2 m/s²) and landed at 20 mm/s. The
  // ramp's own deceleration is at most half the draw acceleration; the lift's cosine profile
  // (10 mm over 0.5 s) peaks at (π²/2)·0.01/0.25 = 0.197 m/s².
  const double a_draw = rig.cfg.motion.draw_accel_m_s2;
  UT_PRINT(("pause: reference acceleration along the paper " + std::to_string(m.max_accel_xy) +
            " m/s², up " + std::to_string(m.max_accel_z) + " m/s², landing " +
            std::to_string(m.landing_v * 1e3) + " mm/s")
               .c_str());
  CHECK_TEXT(m.max_accel_xy <= a_draw / 2 * 1.02, std::to_string(m.max_accel_xy).c_str());
  const double lift = rig.cfg.table.pen_up_lift_m, T = rig.cfg.safety.stop_lift_s;
  const double lift_peak = std::numbers::pi * std::numbers::pi / 2 * lift / (T * T);
  CHECK_TEXT(m.max_accel_z <= lift_peak * 1.02, std::to_string(m.max_accel_z).c_str());
  CHECK(lift_peak <= rig.cfg.motion.travel_accel_m_s2);
  // It lands at rest: the last cycles of a 50-cycle cosine move at most
  // (1 − cos(2π/50))/2 · 10 mm per cycle, 3.9 mm/s (before: 20 mm/s, the lift's speed).
  CHECK_TEXT(m.landing_v <= 4e-3, std::to_string(m.landing_v).c_str());
  CHECK(m.max_lift_v <= rig.cfg.motion.travel_speed_m_s);
  // The pen was at rest on the path when it began to lift: the rows just before the pause
  // move by less than 0.01 mm.
  const LogRecord& a = rig.records[first - 2];
  const LogRecord& b = rig.records[first - 1];
  CHECK(std::hypot(a.p_ref_m[0] - b.p_ref_m[0], a.p_ref_m[1] - b.p_ref_m[1]) < 1e-5);
}

namespace {

// A plan of 2 mm dashes 2 mm apart: every hop is a short one (it rises 3 mm, under the lift).
Plan dashes() {
  Plan p;
  p.source_file = "dashes.yaml";
  for (int i = 0; i < 12; ++i) {
    Stroke s;
    const double x = 0.03 + 0.004 * i;
    s.points_m = {{x, 0.03}, {x + 0.002, 0.03}};
    p.strokes.push_back(s);
  }
  return p;
}

// The rows of a run of `plan` stopped at cycle `stop_at` (after a pause from `pause_on` for
// `pause_cycles`, counted from the first pen-down row, when pause_on ≥ 0).
struct StopRun {
  std::vector<LogRecord> rows;
  double paper = 0, lift = 0;
};

// Checks the stop lifted straight up over where it began to at least one lift above the paper
// before the arm went anywhere else, and says how high the pen was when it began.
double check_stop_lifts(const std::vector<LogRecord>& rows, double paper, double lift) {
  std::size_t k0 = 0;
  while (k0 < rows.size() && rows[k0].phase != Phase::stop_lift &&
         rows[k0].phase != Phase::stop_hold)
    ++k0;
  CHECK_TEXT(k0 < rows.size() && k0 > 0, "no controlled stop");
  const LogRecord& before = rows[k0 - 1];
  double top = -1;
  for (std::size_t k = k0; k < rows.size(); ++k) {
    const LogRecord& r = rows[k];
    if (r.phase == Phase::stop_lift) {
      DOUBLES_EQUAL(before.p_ref_m[0], r.p_ref_m[0], 1e-9);  // straight up
      DOUBLES_EQUAL(before.p_ref_m[1], r.p_ref_m[1], 1e-9);
    }
    if (r.phase == Phase::stop_hold) top = std::max(top, r.p_ref_m[2]);
    if (r.phase == Phase::rest || r.phase == Phase::finished) break;
  }
  CHECK_TEXT(top >= paper + lift - 1e-9,
             ("held " + std::to_string((top - paper) * 1e3) + " mm above the paper").c_str());
  return before.p_ref_m[2] - paper;
}

}  // namespace

TEST(Controller, AStopInAShortHopLiftsThePenToTheFullLiftBeforeTheRestPose) {
  // With a rest pose, the stop's move there sets off from the lifted pen, not from the hop.
  // Stops at every cycle of a hop's rise and fall (10 ms apart) and in the strokes.
  Rig plain(dashes());
  drive_with_pause(plain, -1, 0);
  std::vector<int> hop_rows;
  for (std::size_t k = 0; k < plain.records.size(); ++k) {
    const LogRecord& r = plain.records[k];
    if (r.phase == Phase::draw && r.pen_down == 0 && r.stroke >= 3 && r.stroke < 5)
      hop_rows.push_back(static_cast<int>(k));
  }
  CHECK(hop_rows.size() > 10);
  int lowest_hop = 0;
  double lowest = 1e9;
  for (const int k : hop_rows) {
    Rig rig(dashes());
    // The rest pose: where the arm started.
    rig.cfg.safety.rest_pose_rad.assign(plain.records[0].q.begin(),
                                        plain.records[0].q.begin() + rig.cfg.joints.size());
    rig.build(dashes());
    drive_with_pause(rig, -1, 0, k + 1);
    const double z0 =
        check_stop_lifts(rig.records, rig.cfg.table.drawing_height_m, rig.cfg.table.pen_up_lift_m);
    CHECK(rig.saw(Phase::rest));
    if (z0 < lowest) {
      lowest = z0;
      lowest_hop = k;
    }
  }
  (void)lowest_hop;
  CHECK(lowest < 0.5e-3);  // some stops came right at take-off or landing
}

TEST(Controller, AStopLiftsThePenFromAPausesLiftAndLandingAndWithNoStopLiftTime) {
  // In the pause's lift (0.5 s from its start), its landing (its last 0.5 s), and with
  // safety.stop_lift_s 0.
  Rig paused;
  drive_with_pause(paused, 200, 300, -1);
  int first = -1, last = -1;
  for (std::size_t k = 0; k < paused.records.size(); ++k) {
    if (paused.records[k].phase != Phase::pause) continue;
    if (first < 0) first = static_cast<int>(k);
    last = static_cast<int>(k);
  }
  CHECK(first > 0 && last > first + 100);
  for (const int at : {first + 5, first + 25, last - 40, last - 10}) {
    Rig stopped;
    drive_with_pause(stopped, 200, 300, at);
    check_stop_lifts(stopped.records, stopped.cfg.table.drawing_height_m,
                     stopped.cfg.table.pen_up_lift_m);
  }
  Rig zero;
  zero.cfg.safety.stop_lift_s = 0;
  zero.build(test::squares(1));
  drive_with_pause(zero, -1, 0, 400);
  check_stop_lifts(zero.records, zero.cfg.table.drawing_height_m, zero.cfg.table.pen_up_lift_m);
}

TEST(Controller, AStoppedDrawingRecordsTheStrokeAndThePointItLeft) {
  Rig plain(test::squares(2));  // 4 strokes
  drive_with_pause(plain, -1, 0);
  CHECK(plain.ctl->progress().finished);
  // Stop in the middle of the third stroke (the second square), as the plain run drew it.
  std::vector<int> rows_of_2;
  for (std::size_t k = 0; k < plain.records.size(); ++k) {
    if (plain.records[k].pen_down != 0 && plain.records[k].stroke == 2)
      rows_of_2.push_back(static_cast<int>(k));
  }
  CHECK(rows_of_2.size() > 100);
  Rig stopped(test::squares(2));
  const Paused q = drive_with_pause(stopped, -1, 0, rows_of_2[rows_of_2.size() / 2]);
  CHECK(q.end > 0);
  CHECK(stopped.ctl->reason() == StopReason::signal);
  const Progress pr = stopped.ctl->progress();
  CHECK(!pr.finished);
  // The last pen-down row before the stop is where it says the pen left the paper.
  const LogRecord* last = nullptr;
  for (const LogRecord& r : stopped.records) {
    if (r.pen_down != 0) last = &r;
  }
  CHECK(last != nullptr);
  CHECK(pr.in_stroke);
  LONGS_EQUAL(2, pr.completed);
  LONGS_EQUAL(last->stroke, pr.completed);
  DOUBLES_EQUAL(last->p_ref_m[0], pr.x_m, 1e-9);
  DOUBLES_EQUAL(last->p_ref_m[1], pr.y_m, 1e-9);
  CHECK(pr.point >= 0 && pr.point < 4);
  // Stopped in the hop after it: that stroke is complete, no stroke is under way.
  int in_hop = -1;
  for (std::size_t k = static_cast<std::size_t>(rows_of_2.back()) + 5; k < plain.records.size();
       ++k) {
    if (plain.records[k].phase == Phase::draw && plain.records[k].pen_down == 0) {
      in_hop = static_cast<int>(k) + 20;
      break;
    }
  }
  Rig hop(test::squares(2));
  drive_with_pause(hop, -1, 0, in_hop);
  const Progress ph = hop.ctl->progress();
  CHECK(!ph.in_stroke);
  LONGS_EQUAL(3, ph.completed);
}

TEST(Controller, AStopInATouchOffsDescentOrRetractLiftsThePenToTheFullLift) {
  // The loopback arm has no table: the descent goes its whole travel (10 mm below the paper),
  // then retracts. Before, only a stop in the descent lifted, and only by one lift from where
  // it was: from 8 mm below the paper to 2 mm above it.
  const test::TwoPointTouchOff t;
  const Plan& dots = t.dots;
  const ProbeOptions& probe = t.probe;
  auto with_probe = [&](Rig& rig) {
    rig.ctl->set_probe(probe);
    hal::JointState s;
    (void)rig.backend->read(s);
    CHECK(rig.ctl->start(s).ok());
  };
  Rig plain(dots);
  with_probe(plain);
  drive_with_pause(plain, -1, 0);
  CHECK(plain.ctl->reason() == StopReason::no_contact);
  // The probe rows: going down, then the retract (the reference rising).
  int down = -1, up = -1;
  for (std::size_t k = 1; k < plain.records.size(); ++k) {
    const LogRecord& r = plain.records[k];
    if (r.phase != Phase::probe) continue;
    const double dz = r.p_ref_m[2] - plain.records[k - 1].p_ref_m[2];
    if (dz < 0 && r.p_ref_m[2] < plain.cfg.table.drawing_height_m - 0.008 && down < 0)
      down = static_cast<int>(k);
    if (dz > 0 && down >= 0 && up < 0 && r.p_ref_m[2] < plain.cfg.table.drawing_height_m)
      up = static_cast<int>(k) + 20;
  }
  CHECK(down > 0 && up > down);
  for (const int at : {down, up}) {
    Rig rig(dots);
    with_probe(rig);
    drive_with_pause(rig, -1, 0, at);
    CHECK(rig.ctl->reason() == StopReason::signal);
    const double z0 =
        check_stop_lifts(rig.records, rig.cfg.table.drawing_height_m, rig.cfg.table.pen_up_lift_m);
    CHECK(z0 < 0);  // it began below the paper
  }
}

namespace {

// The square (pen 1) then its diagonal (pen 2): one pen change between them. `go_on_after`:
// cycles the arm waits parked before the operator's toggle; `stop_in_wait`: a stop instead.
struct Changed {
  int waited = 0, end = -1;
  std::size_t first_change = 0, last_change = 0;
};
Changed drive_with_change(Rig& rig, int go_on_after, bool stop_in_wait = false,
                          int pause_after_go_on = -1) {
  DrawStops stops;
  stops.count = 1;
  stops.at[0] = {0, false};
  const Result<> set = rig.ctl->set_stops(stops);
  if (!set) FAIL(set.error().c_str());
  hal::JointState s;
  hal::JointCommand cmd;
  LogRecord rec;
  Changed c;
  bool toggle = false, stop = false;
  int since_go_on = -1;
  for (int k = 0; k < 30000; ++k) {
    const hal::Status st = rig.backend->read(s);
    if (rig.ctl->waiting_for_operator() && rig.ctl->phase() == Phase::change) {
      if (++c.waited == go_on_after) {
        if (stop_in_wait) {
          stop = true;
        } else {
          toggle = !toggle;
          since_go_on = 0;
        }
      }
    }
    if (since_go_on >= 0 && pause_after_go_on >= 0) {  // a pause of 1 s after the change
      ++since_go_on;
      if (since_go_on == pause_after_go_on || since_go_on == pause_after_go_on + 100)
        toggle = !toggle;
    }
    CycleInput in{k * 0.01, 0.01, 0, st, stop, false, toggle};
    const bool more = rig.ctl->step(in, s, cmd, rec);
    (void)rig.backend->write(cmd);
    if (rec.phase == Phase::change) {
      if (c.first_change == 0) c.first_change = rig.records.size();
      c.last_change = rig.records.size();
    }
    rig.records.push_back(rec);
    rig.clock.sleep_until_ns(rig.clock.now_ns() + 10'000'000);
    if (!more) {
      c.end = k;
      break;
    }
  }
  (void)rig.backend->deactivate();
  return c;
}

Plan two_pens() {
  Plan p = test::squares(1);
  p.pens = {{"outline", "#000000"}, {"red", "#ff0000"}};
  p.strokes[1].pen = 1;
  return p;
}

}  // namespace

TEST(Controller, APenChangeParksTheArmWaitsForTheOperatorAndLandsTheNewPenOnTheNextStroke) {
  const Plan plan = two_pens();
  Rig rig(plan);
  const Changed c = drive_with_change(rig, 150, false, 120);
  CHECK(c.end > 0);
  CHECK(rig.ctl->reason() == StopReason::done);
  CHECK(c.first_change > 0);
  const LogRecord& before = rig.records[c.first_change - 1];
  CHECK(before.pen_down == 1);
  LONGS_EQUAL(0, before.stroke);
  // Up from the square's end: straight up, and (this set-up has no rest pose nor a pen change
  // pose) parked there, kChangeRiseM above the lift, waiting; never on the paper.
  const double z_paper = before.p_ref_m[2], lift = rig.cfg.table.pen_up_lift_m;
  const auto& sq = plan.strokes[0].points_m.back();
  DOUBLES_EQUAL(sq[0], before.p_ref_m[0], 0.3e-3);
  DOUBLES_EQUAL(sq[1], before.p_ref_m[1], 0.3e-3);
  int parked = 0;
  double lowest_parked = 1e9, lowest_away = 1e9;
  for (std::size_t k = c.first_change; k <= c.last_change; ++k) {
    const LogRecord& r = rig.records[k];
    CHECK(r.phase == Phase::change);
    CHECK(r.pen_down == 0);
    CHECK(r.p_ref_m[2] >= z_paper - 1e-9);
    // Off the lift's vertical, one lift above the paper or higher (the way to the park pose
    // and back, by the set-up's joint moves).
    if (std::hypot(r.p_ref_m[0] - sq[0], r.p_ref_m[1] - sq[1]) > 2.5e-3)
      lowest_away = std::min(lowest_away, r.p_ref_m[2]);
    if (k > c.first_change && rig.records[k - 1].q_ref == r.q_ref) {
      ++parked;
      lowest_parked = std::min(lowest_parked, r.p_ref_m[2]);
    }
  }
  CHECK_TEXT(parked >= 150, std::to_string(parked).c_str());
  DOUBLES_EQUAL(z_paper + lift + Controller::kChangeRiseM, lowest_parked, 1e-9);
  CHECK(lowest_away >= z_paper + lift - 1e-6);
  // After it: the hop's top, then the diagonal drawn whole with the new pen; the square is
  // never touched again.
  bool on_square_after = false;
  const LogRecord* first_down = nullptr;
  for (std::size_t k = c.last_change + 1; k < rig.records.size(); ++k) {
    const LogRecord& r = rig.records[k];
    if (r.pen_down == 0) continue;
    if (first_down == nullptr) first_down = &r;
    on_square_after = on_square_after || r.stroke == 0;
  }
  CHECK(!on_square_after);
  CHECK(first_down != nullptr);
  const auto& d0 = plan.strokes[1].points_m.front();
  DOUBLES_EQUAL(d0[0], first_down->p_ref_m[0], 0.3e-3);
  DOUBLES_EQUAL(d0[1], first_down->p_ref_m[1], 0.3e-3);
  const Progress pr = rig.ctl->progress();
  CHECK(pr.finished);
  LONGS_EQUAL(2, pr.completed);
  LONGS_EQUAL(1, pr.changes);
  CHECK_TEXT(pr.changed_s > 1.5 + 0.5, std::to_string(pr.changed_s).c_str());
  // The pause after the change is a pause (the toggle that went on is not one).
  LONGS_EQUAL(1, pr.pauses);
  CHECK(rig.saw(Phase::pause));
}

TEST(Controller, AStopWhileParkedForAPenChangeKeepsTheSquareDoneAndTheDiagonalToDo) {
  Rig rig(two_pens());
  const Changed c = drive_with_change(rig, 50, true);
  CHECK(c.end > 0);
  CHECK(rig.ctl->reason() == StopReason::signal);
  const Progress pr = rig.ctl->progress();
  CHECK(!pr.finished);
  LONGS_EQUAL(1, pr.completed);
  CHECK(!pr.in_stroke);
  CHECK(pr.at_change);
  for (std::size_t k = c.last_change + 1; k < rig.records.size(); ++k)
    CHECK(rig.records[k].pen_down == 0);
}

TEST(Controller, StopsGoBetweenStrokesInOrder) {
  Rig rig(two_pens());
  DrawStops stops;
  stops.count = 1;
  stops.at[0] = {1, false};  // after the last stroke: nothing to change for
  STRCMP_CONTAINS("a stop after stroke 2 of 2", rig.ctl->set_stops(stops).error().c_str());
}

TEST(Controller, APenChangeGoesToThePenChangePoseAndBackAboveThePaper) {
  Rig rig(two_pens());
  // safety.pen_change_pose: the arm 40 mm above the region's middle.
  kinematics::DrivenJoints d, seed = kinematics::DrivenJoints::Zero();
  CHECK(table_ik(*rig.g, Eigen::Vector3d(0.06, 0.04, 0.04), seed, d) == kinematics::IkStatus::ok);
  const auto layout = rig.cfg.layout();
  std::vector<double> pose(rig.cfg.joints.size(), 0.0);
  for (std::size_t k = 0; k < 3; ++k) pose[layout.driven[k]] = d[static_cast<int>(k)];
  rig.cfg.safety.pen_change_pose_rad = pose;
  rig.build(two_pens());
  const Changed c = drive_with_change(rig, 100);
  CHECK(rig.ctl->reason() == StopReason::done);
  const double z_paper = rig.records[c.first_change - 1].p_ref_m[2];
  const double lift = rig.cfg.table.pen_up_lift_m;
  int parked = 0;
  double lowest_moving = 1e9;
  for (std::size_t k = c.first_change + 1; k <= c.last_change; ++k) {
    const LogRecord& r = rig.records[k];
    if (rig.records[k - 1].q_ref == r.q_ref) {
      ++parked;
      DOUBLES_EQUAL(0.06, r.p_ref_m[0], 1e-6);
      DOUBLES_EQUAL(0.04, r.p_ref_m[1], 1e-6);
      DOUBLES_EQUAL(0.04, r.p_ref_m[2], 1e-6);
    } else if (r.p_ref_m[2] > z_paper + lift - 1e-9) {
      continue;
    } else {
      lowest_moving = std::min(lowest_moving, r.p_ref_m[2]);  // the lift off the stroke
    }
  }
  CHECK(parked >= 100);
  CHECK(lowest_moving >= z_paper - 1e-9);
  UT_PRINT(("pen change pose: parked " + std::to_string(parked) + " cycles, " +
            std::to_string(rig.ctl->progress().changed_s) + " s later")
               .c_str());
}
