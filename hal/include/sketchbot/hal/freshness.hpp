// What CAN backends share about their joints' replies: counting the cycles a joint went
// unanswered, and the stamp and stale mask of the state they return (JointState). Real-time
// safe; header only.
#pragma once

#include <cstddef>
#include <cstdint>

#include "sketchbot/hal/backend.hpp"

namespace sketchbot::hal {

/// One cycle of a joint's replies: resets the run of misses when it answered, else counts the
/// miss. True when this makes `limit` or more misses in a row (the backend's silent fault).
constexpr bool count_reply(bool answered, std::uint64_t& missed, int& consecutive,
                           int limit) noexcept {
  if (answered) {
    consecutive = 0;
    return false;
  }
  ++missed;
  return ++consecutive >= limit;
}

/// Builds a JointState's stamp (the oldest joint's: one stale joint must not hide behind the
/// others' fresh replies; 0 when one has none yet) and its stale mask.
class StateStamp {
 public:
  /// Joint i: whether it has a measurement at all, when it arrived, whether it is fresh now.
  constexpr void add(std::size_t i, bool have, std::int64_t stamp_ns, bool fresh) noexcept {
    if (!have) {
      oldest_ = 0;
    } else if (stamp_ns < oldest_) {
      oldest_ = stamp_ns;
    }
    if (!have || !fresh) stale_ |= 1u << i;
  }
  /// Writes stamp and mask into `s`; true when some joint is stale (the state is degraded).
  constexpr bool write(JointState& s) const noexcept {
    s.stamp_ns = static_cast<std::uint64_t>(oldest_ == kNone ? 0 : oldest_);
    s.stale_joints = stale_;
    return stale_ != 0;
  }

 private:
  static constexpr std::int64_t kNone = INT64_MAX;
  std::int64_t oldest_ = kNone;
  std::uint32_t stale_ = 0;
};

}  // namespace sketchbot::hal
