// One run of the hard loop from start-up to shutdown, the same for every program that runs
// it (sketchd, sketch-jitter):
//
//   configure → prepare → real-time settings → activate → first read + controller start →
//   started → loop → deactivate → close
//
// Once activate() has succeeded, deactivate() runs on every path out (an RAII guard), and its
// failure is reported in the result, never swallowed. The backend is closed on every path.
// Install signal handlers before calling: a SIGINT from activate() on is then a controlled stop.
// Start-up code around the loop; the loop itself is run_loop().
#pragma once

#include <atomic>
#include <functional>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/rt/controller.hpp"
#include "sketchbot/rt/loop.hpp"
#include "sketchbot/rt/thread_settings.hpp"
#include "sketchbot/rt/timing.hpp"

namespace sketchbot::rt {

/// The caller's parts of the sequence; each may be empty.
struct SessionSteps {
  /// After configure(), before the real-time settings and activate(): everything that takes
  /// time is done before the actuators are energised.
  std::function<Result<>()> prepare;
  /// The real-time settings took effect (or not): report them.
  std::function<void(const RealtimeReport&)> realtime_applied;
  /// After activate() and the controller's start, before the first cycle.
  std::function<Result<>()> started;
};

struct SessionResult {
  /// ok, or the step that failed and why ("backend: ...", "real-time settings: ...").
  Result<> startup;
  bool ran = false;  ///< the loop ran
  LoopResult loop;
  RealtimeReport realtime;
  /// deactivate()'s outcome: ok when it succeeded or was never needed.
  Result<> deactivated;
  bool was_active = false;  ///< activate() succeeded (so deactivate() ran)
  /// The backend's report() after deactivation, before close().
  hal::BackendReport backend;
  /// Wall time from activate()'s return to the loop's start: the first read, the controller's
  /// start and the `started` step, while the backend is energised and nothing commands it (the
  /// log, its thread and the memory lock come before activate()). -1: the loop never started.
  std::int64_t startup_gap_ns = -1;
};

struct SessionParts {
  hal::Backend& backend;  ///< as built, not configured
  hal::Clock& clock;      ///< the one the backend was built with
  const config::LoopConfig& loop_config;
  LoopOptions loop;
  Controller& controller;
  LoopTiming& timing;
  core::SpscRing<LogRecord>* log = nullptr;
  const std::atomic<bool>& stop;
};

SessionResult run_session(const SessionParts& parts, const SessionSteps& steps = {});

}  // namespace sketchbot::rt
