// The loop thread's real-time settings: SCHED_FIFO priority, CPU affinity, mlockall and a
// prefaulted stack and heap. Start-up code; each refusal is a clear message, and the config's
// policy says whether it is a warning or the end (loop.on_permission_denied).
#pragma once

#include <string>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"

namespace sketchbot::rt {

struct RealtimeReport {
  std::vector<std::string> applied;   ///< what took effect
  std::vector<std::string> warnings;  ///< what did not (policy `warn`)
};

/// Applies the loop config to the calling thread: what took effect and what did not, or why
/// it stopped (a refusal under policy `refuse`).
Result<RealtimeReport> apply_realtime(const config::LoopConfig& loop);

/// Touches `bytes` of stack so the pages exist before the loop (no page faults in it).
void prefault_stack(std::size_t bytes = 256 * 1024) noexcept;

}  // namespace sketchbot::rt
