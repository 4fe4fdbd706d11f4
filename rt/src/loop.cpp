#include "sketchbot/rt/loop.hpp"

#include <algorithm>
#include <thread>

namespace sketchbot::rt {
namespace {

constexpr std::int64_t kLogStallNs = 5'000'000'000;

// Virtual clock only (no real-time budget): lets the log writer run.
void wait_for_log_writer() noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the virtual clock waits for the log writer: nothing is real time");
  std::this_thread::yield();
}

}  // namespace

namespace {

// The operator's inputs besides the signals: the robot's button, whose press toggles the pause
// as SIGUSR1 does (on top of LoopOptions::pause) and whose long press is the controlled stop.
struct OperatorInput {
  RobotButton button;
  hal::MonotonicClock real;
  bool toggled = false, stop = false;
  RobotButton::Event update(const hal::JointState& s, double dt, LoopResult& r) noexcept {
    const RobotButton::Event e = button.update((s.buttons & hal::button::operator_mask) != 0, dt);
    if (e == RobotButton::Event::press) {
      toggled = !toggled;
      ++r.button_presses;
    } else if (e == RobotButton::Event::long_press) {
      stop = true;
      r.button_long_press = true;
    }
    return e;
  }
  // A person's wait (a pause held, the arm parked for a pen change) runs in real time on a
  // virtual clock too: nothing is simulated faster than the operator works.
  void wait_in_real_time(const Controller& c, std::int64_t period_ns) noexcept {
    if (c.waiting_for_operator()) real.sleep_until_ns(hal::monotonic_ns() + period_ns);
  }
  [[nodiscard]] bool pause(const std::atomic<bool>* wanted) const noexcept {
    return (wanted != nullptr && wanted->load(std::memory_order_relaxed)) != toggled;
  }
};

}  // namespace

LoopResult run_loop(const LoopOptions& o, hal::Backend& backend, hal::Clock& clock,
                    Controller& controller, LoopTiming& timing, core::SpscRing<LogRecord>* log,
                    const std::atomic<bool>& stop) noexcept SKETCHBOT_NONBLOCKING {
  LoopResult r;
  const hal::Pacing pacing = backend.pacing();
  if (const char* misfit = hal::clock_misfit(pacing, clock.is_virtual())) {
    r.refused = misfit;
    return r;
  }
  timing.period_ns = o.period_ns;
  timing.pacing = pacing;
  const bool virtual_clock = clock.is_virtual();
  OperatorInput op;
  const double period_s = static_cast<double>(o.period_ns) * 1e-9;
  hal::JointState state;
  hal::JointCommand cmd;
  LogRecord rec;
  double bucket = 0;
  const double drain = static_cast<double>(o.overrun_fault_after) / o.overrun_window_cycles;
  auto overrun = [&](std::int64_t missed) {
    ++timing.overruns;
    timing.missed_slots += static_cast<std::uint64_t>(missed);
    bucket += 1;
  };
  auto on_time = [&] { bucket = bucket > drain ? bucket - drain : 0; };
  // The log: on the real clock a full ring drops the record (counted: the loop never waits);
  // on the virtual clock nothing is real-time, so it waits for the writer (back-pressure),
  // up to kLogStallNs of wall time once, after which a writer that is gone is not waited for.
  const bool back_pressure = clock.is_virtual();
  bool writer_stalled = false;
  auto push_log = [&](core::SpscRing<LogRecord>& ring, const LogRecord& record) {
    if (!back_pressure || writer_stalled) {
      ring.push(record);
      return;
    }
    if (ring.try_push(record)) return;
    const std::int64_t give_up = hal::monotonic_ns() + kLogStallNs;
    while (!ring.try_push(record)) {
      if (hal::monotonic_ns() > give_up) {
        writer_stalled = true;
        ring.count_drop();
        return;
      }
      wait_for_log_writer();
    }
  };
  std::int64_t next = clock.now_ns() + o.period_ns;
  std::int64_t prev_tick = o.previous_tick_ns;
  // A freeze (SIGSTOP and SIGCONT, a debugger, a starved process): a cycle that starts
  // stall_fault_ns or more after its slot. The arm held its last command all that time, so it
  // is a fault on resumption, not one more overrun.
  std::int64_t prev_wake = 0;
  double t = 0;
  hal::Status write_status = hal::Status::ok;
  std::uint64_t k = 0;
  for (;; ++k) {
    std::int64_t wake = 0;
    if (pacing == hal::Pacing::sleep) {
      {
        SKETCHBOT_RT_BLOCKING_OK("the loop's own pacing: clock_nanosleep to the next deadline");
        clock.sleep_until_ns(next);
      }
      wake = clock.now_ns();
      timing.wake_latency.add(wake - next);
    } else {
      wake = hal::monotonic_ns();
    }
    std::int64_t stalled_ns = 0;
    if (pacing == hal::Pacing::sleep && prev_wake > 0 && o.stall_fault_ns > 0) {
      const std::int64_t late = wake - prev_wake - o.period_ns;
      if (late >= o.stall_fault_ns) stalled_ns = late;
    }
    prev_wake = wake;
    const hal::Status read_status = backend.read(state);
    // The state's age: on the loop's timer, against this cycle's deadline (a loop that woke
    // late is the overrun policy's business, not stale feedback: a 30 ms scheduling stall on a
    // shared machine must not read as a dead joint); otherwise against the time read()
    // returned (it may have blocked for the device's tick).
    const std::int64_t measured_at = pacing == hal::Pacing::sleep ? next : clock.now_ns();
    double dt = period_s;
    if (pacing == hal::Pacing::hardware) {
      // The device's tick has come: the cycle's dt is the time since the last one.
      const std::int64_t now = clock.now_ns();
      wake = hal::monotonic_ns();
      if (prev_tick > 0) {
        const std::int64_t interval = now - prev_tick;
        timing.tick_interval.add(interval);
        dt = static_cast<double>(interval) * 1e-9;
        if (o.stall_fault_ns > 0 && interval - o.period_ns >= o.stall_fault_ns) {
          stalled_ns = interval - o.period_ns;
          // The controller's time goes on by one period: the path does not jump ahead.
          dt = period_s;
        }
        if (2 * interval > 3 * o.period_ns) {
          overrun((interval + o.period_ns / 2) / o.period_ns - 1);
        } else {
          on_time();
        }
      }
      prev_tick = now;
    }
    if (stalled_ns > 0) bucket = std::max(bucket, static_cast<double>(o.overrun_fault_after));
    const bool overrun_fault = bucket >= o.overrun_fault_after;
    const bool limit = o.max_cycles != 0 && k >= o.max_cycles;
    if (limit) r.hit_cycle_limit = true;
    const bool stop_requested = stop.load(std::memory_order_relaxed) || limit;
    // A write that failed last cycle stops the controller now, whatever read() says.
    const hal::Status status = hal::worst(read_status, write_status);
    const RobotButton::Event pressed = op.update(state, dt, r);
    const CycleInput in{
        t,          dt,     measured_at, status, stop_requested, overrun_fault, op.pause(o.pause),
        stalled_ns, op.stop};
    const bool more = controller.step(in, state, cmd, rec);
    rec.button = static_cast<std::uint8_t>(pressed);
    write_status = backend.write(cmd);
    if (write_status == hal::Status::fault) ++r.write_faults;
    const std::int64_t done = hal::monotonic_ns();
    timing.compute.add(done - wake);
    ++timing.cycles;
    rec.cycle = k;
    if (log != nullptr) push_log(*log, rec);
    if (pacing == hal::Pacing::lockstep) clock.sleep_until_ns(clock.now_ns() + o.period_ns);
    if (virtual_clock) op.wait_in_real_time(controller, o.period_ns);
    r.controller_time_s = t + dt;
    if (!more) break;
    if (pacing == hal::Pacing::hardware) {
      t += dt;
    } else {
      t = static_cast<double>(k + 1) * period_s;
    }
    if (pacing == hal::Pacing::sleep) {
      next += o.period_ns;
      if (done > next) {
        const std::int64_t missed = (done - next) / o.period_ns + 1;
        overrun(missed);
        next += missed * o.period_ns;
      } else {
        on_time();
      }
    }
  }
  r.cycles = k + 1;
  if (log != nullptr) r.log_dropped = log->dropped();
  return r;
}

}  // namespace sketchbot::rt
