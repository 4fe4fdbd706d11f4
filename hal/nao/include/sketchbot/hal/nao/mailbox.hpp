// A lock-free single-producer single-consumer mailbox for the newest value (a triple buffer):
// the writer never waits for the reader and the reader always gets the latest complete value.
// Used between the DCM's real-time thread and the loop thread, in both directions.
// publish() and take() are wait-free: one atomic exchange each, no allocation.
#pragma once

#include <array>
#include <atomic>
#include <cstdint>

namespace sketchbot::hal::nao {

template <class T>
class Mailbox {
 public:
  /// The writer's slot: fill it, then publish().
  T& back() noexcept { return slots_[back_]; }
  void publish() noexcept {
    // Swap the back slot with the middle one and mark it fresh.
    const std::uint8_t old =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kFresh), std::memory_order_acq_rel);
    back_ = old & kIndex;
  }
  /// The reader: true when a value newer than the last take() arrived; `front()` holds it.
  bool take() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kFresh) == 0) return false;
    const std::uint8_t old = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = old & kIndex;
    return true;
  }
  [[nodiscard]] const T& front() const noexcept { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kFresh = 0x4, kIndex = 0x3;
  std::array<T, 3> slots_{};
  std::uint8_t back_ = 0, front_ = 1;
  std::atomic<std::uint8_t> middle_{2};
};

}  // namespace sketchbot::hal::nao
