#include "sketchbot/rt/loop.hpp"

#include <cerrno>
#include <ctime>

namespace sketchbot::rt {
namespace {

void sleep_until(std::int64_t deadline_ns) noexcept {
  timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000),
              static_cast<long>(deadline_ns % 1'000'000'000)};
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
}

}  // namespace

LoopResult run_loop(const LoopOptions& o, hal::Backend& backend, Controller& controller,
                    LoopTiming& timing, hal::SpscRing<LogRecord>* log,
                    const std::atomic<bool>& stop) noexcept {
  LoopResult r;
  timing.period_ns = o.period_ns;
  timing.real_clock = o.real_clock;
  const double dt = static_cast<double>(o.period_ns) * 1e-9;
  hal::JointState state;
  hal::JointCommand cmd;
  LogRecord rec;
  double bucket = 0;
  const double drain = static_cast<double>(o.overrun_fault_after) / o.overrun_window_cycles;
  std::int64_t next = hal::monotonic_ns() + o.period_ns;
  std::uint64_t k = 0;
  for (;; ++k) {
    std::int64_t wake;
    if (o.real_clock) {
      sleep_until(next);
      wake = hal::monotonic_ns();
      timing.wake_latency.add(wake - next);
    } else {
      wake = hal::monotonic_ns();
    }
    const hal::Status st = backend.read(state);
    const bool overrun_fault = bucket >= o.overrun_fault_after;
    const bool limit = o.max_cycles != 0 && k >= o.max_cycles;
    if (limit) r.hit_cycle_limit = true;
    const bool stop_requested = stop.load(std::memory_order_relaxed) || limit;
    const bool more = controller.step(static_cast<double>(k) * dt, dt, state, st, stop_requested,
                                      overrun_fault, cmd, rec);
    backend.write(cmd);
    const std::int64_t done = hal::monotonic_ns();
    timing.compute.add(done - wake);
    ++timing.cycles;
    if (log != nullptr) log->push(rec);
    if (!o.real_clock && o.virtual_clock != nullptr) o.virtual_clock->advance_ns(o.period_ns);
    if (!more) break;
    if (o.real_clock) {
      next += o.period_ns;
      if (done > next) {
        ++timing.overruns;
        const std::int64_t missed = (done - next) / o.period_ns + 1;
        timing.missed_slots += static_cast<std::uint64_t>(missed);
        next += missed * o.period_ns;
        bucket += 1;
      } else {
        bucket = bucket > drain ? bucket - drain : 0;
      }
    }
  }
  r.cycles = k + 1;
  if (log != nullptr) r.log_dropped = log->dropped();
  return r;
}

}  // namespace sketchbot::rt
