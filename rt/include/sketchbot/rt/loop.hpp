// The hard loop: wait for the tick → read → controller step → write → stats and log.
//
// The backend's pacing() says who sets the tick (docs/architecture.md):
//   sleep     clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME) to absolute deadlines,
//             `next += period` (no drift), EINTR retried. A cycle that ends after the next
//             deadline is an overrun: the loop stays on the same grid and skips the missed
//             slots (counted), and a leaky bucket (+1 per overrun, −fault_after/window_cycles
//             per on-time cycle) makes it a fault when full (loop.overrun).
//   lockstep  no sleeping: the virtual clock advances one period per cycle, in step with the
//             simulated backend.
// On a virtual clock, while the controller waits for the operator (a pause held, a pen change
// parked), each cycle also sleeps one real period: a person's wait is not simulated faster
// than it happens.
//   hardware  read() blocks until the device's tick; the cycle's dt is the measured time
//             since the previous tick (not necessarily the nominal period). A tick later than
//             1.5 periods counts as an overrun, with the same bucket.
// write()'s status is passed into the next cycle's step together with read()'s, so a failed
// write stops the controller at once (backend fault: limp, then the caller deactivates). Log
// records go into an SPSC ring that a writer thread empties; a full ring drops and counts,
// never blocks.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <atomic>
#include <cstdint>

#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/rt/button.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/timing.hpp"

namespace sketchbot::rt {

struct LoopOptions {
  std::int64_t period_ns = 10'000'000;
  /// After this many cycles the loop asks the controller for a controlled stop (as a signal
  /// would) and runs until it has finished. 0 = no limit.
  std::uint64_t max_cycles = 0;
  int overrun_fault_after = 5;
  int overrun_window_cycles = 100;
  /// Hardware pacing: when the tick before the first cycle came (the session's start-up read),
  /// so the first cycle's dt is measured too. 0: unknown, the first dt is the period.
  std::int64_t previous_tick_ns = 0;
  /// Real clock: a cycle that starts this much later than its slot (a freeze: SIGSTOP and
  /// SIGCONT, a debugger, a starved process) fills the overrun bucket at once, so the
  /// controlled stop starts on resumption. 0: off. Above the longest scheduling stall a loaded
  /// machine shows (docs/sketchd.md).
  std::int64_t stall_fault_ns = 500'000'000;
  /// Read each cycle (relaxed): a pause is wanted (CycleInput::pause_requested). Null: never.
  const std::atomic<bool>* pause = nullptr;
};

struct LoopResult {
  std::uint64_t cycles = 0;
  bool hit_cycle_limit = false;
  /// Log records lost to a full ring: the real clock drops (never waits); the virtual clock
  /// waits for the writer and drops only when it has been stalled for 5 s.
  std::uint64_t log_dropped = 0;
  std::uint64_t write_faults = 0;  ///< cycles whose write() said fault
  /// The robot's button (JointState::buttons, RobotButton): presses that toggled the pause,
  /// and whether a long press stopped the drawing.
  int button_presses = 0;
  bool button_long_press = false;
  /// The controller time the run covered: the last step's t plus its dt (cycles × period,
  /// except with hardware pacing, where each cycle is the measured tick).
  double controller_time_s = 0;
  /// Set (and nothing run) when the backend's pacing does not fit the clock: lockstep needs a
  /// virtual clock, sleep a real one.
  const char* refused = nullptr;
};

/// Runs until the controller finishes (or max_cycles). `clock` is the one the backend was
/// built with. `stop` is polled each cycle (set it from a signal handler). The backend must be
/// active; the caller deactivates it afterwards. Real-time safe inside: the loop body
/// allocates nothing.
LoopResult run_loop(const LoopOptions& o, hal::Backend& backend, hal::Clock& clock,
                    Controller& controller, LoopTiming& timing, core::SpscRing<LogRecord>* log,
                    const std::atomic<bool>& stop) noexcept SKETCHBOT_NONBLOCKING;

}  // namespace sketchbot::rt
