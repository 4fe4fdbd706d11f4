#include "sketchbot/rt/session.hpp"

namespace sketchbot::rt {
namespace {

// Closes the backend on every path out.
class Closer {
 public:
  explicit Closer(hal::Backend& b) noexcept : b_(b) {}
  Closer(const Closer&) = delete;
  Closer& operator=(const Closer&) = delete;
  ~Closer() { b_.close(); }

 private:
  hal::Backend& b_;
};

// Once armed (activate() succeeded), deactivates on every path out and records the outcome.
class Deactivator {
 public:
  Deactivator(hal::Backend& b, SessionResult& out) noexcept : b_(b), out_(out) {}
  Deactivator(const Deactivator&) = delete;
  Deactivator& operator=(const Deactivator&) = delete;
  ~Deactivator() { now(); }
  void arm() noexcept {
    armed_ = true;
    out_.was_active = true;
  }
  void now() {
    if (!armed_) return;
    armed_ = false;
    Result<> r = b_.deactivate();
    if (!r) out_.deactivated = with_context("deactivate: ", r);
  }

 private:
  hal::Backend& b_;
  SessionResult& out_;
  bool armed_ = false;
};

}  // namespace

SessionResult run_session(const SessionParts& p, const SessionSteps& steps) {
  SessionResult out;
  Closer closer(p.backend);
  if (Result<> r = p.backend.configure(); !r) {
    out.startup = with_context("backend: ", r);
    return out;
  }
  if (steps.prepare) {
    if (Result<> r = steps.prepare(); !r) {
      out.startup = r;
      return out;
    }
  }
  Result<RealtimeReport> rt = apply_realtime(p.loop_config);
  if (!rt) {
    out.startup = Error{rt.error()};
    return out;
  }
  out.realtime = *rt;
  if (steps.realtime_applied) steps.realtime_applied(out.realtime);
  Deactivator deactivator(p.backend, out);
  {
    Result<> r = p.backend.activate();
    // A backend may have energised part of its actuators before failing: deactivate anyway.
    deactivator.arm();
    if (!r) {
      out.startup = with_context("backend: ", r);
      deactivator.now();
      out.backend = p.backend.report();
      return out;
    }
  }
  // The approach is planned from the first state, so it must be complete: a degraded read (a
  // missed tick, a silent joint) is read again, up to kFirstReadTries ticks.
  const std::int64_t active_at_ns = hal::monotonic_ns();
  constexpr int kFirstReadTries = 10;
  hal::JointState state;
  hal::Status first = hal::Status::degraded;
  for (int i = 0; i < kFirstReadTries && first == hal::Status::degraded; ++i) {
    first = p.backend.read(state);
  }
  const std::int64_t first_tick_ns = p.clock.now_ns();
  if (first == hal::Status::fault) {
    out.startup = fail("the backend's first read failed");
  } else if (first == hal::Status::degraded) {
    out.startup = fail("the backend gave no complete state in " + std::to_string(kFirstReadTries) +
                       " reads; not planning a move from it");
  } else {
    out.startup = p.controller.start(state);
  }
  if (out.startup && steps.started) out.startup = steps.started();
  if (!out.startup) {
    deactivator.now();
    out.backend = p.backend.report();
    return out;
  }
  LoopOptions lo = p.loop;
  // A hardware-paced backend's first read returned at a tick: the loop measures from there.
  if (p.backend.pacing() == hal::Pacing::hardware) lo.previous_tick_ns = first_tick_ns;
  out.startup_gap_ns = hal::monotonic_ns() - active_at_ns;
  out.loop = run_loop(lo, p.backend, p.clock, p.controller, p.timing, p.log, p.stop);
  out.ran = out.loop.refused == nullptr;
  if (out.loop.refused != nullptr) out.startup = fail(out.loop.refused);
  // Stiffness off, whatever happened.
  deactivator.now();
  out.backend = p.backend.report();
  return out;
}

}  // namespace sketchbot::rt
