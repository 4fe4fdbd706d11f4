// A fixed-capacity single-producer / single-consumer ring (lock-free, wait-free).
//
// One thread calls push(), one other thread calls pop(); neither blocks or allocates. The
// storage is allocated once, at construction (start-up). A full ring refuses the push and
// counts it: push() returns false, dropped() tells how many were lost. try_push() refuses
// without counting, for a producer that may wait (back-pressure).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <memory>

#include "sketchbot/core/rt_annotations.hpp"

namespace sketchbot::core {

template <class T>
class SpscRing {
 public:
  /// Capacity is rounded up to a power of two (at least 2).
  explicit SpscRing(std::size_t capacity) {
    std::size_t n = 2;
    while (n < capacity) n <<= 1;
    mask_ = n - 1;
    slots_ = std::make_unique<T[]>(n);
  }

  [[nodiscard]] std::size_t capacity() const noexcept { return mask_ + 1; }

  /// Producer side. False (and counted) when the ring is full.
  bool push(const T& item) noexcept SKETCHBOT_NONBLOCKING {
    if (try_push(item)) return true;
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return false;
  }

  /// Producer side: false when the ring is full, not counted (the caller waits and retries,
  /// or gives up with count_drop()).
  bool try_push(const T& item) noexcept SKETCHBOT_NONBLOCKING {
    const std::size_t head = head_.load(std::memory_order_relaxed);
    const std::size_t tail = tail_.load(std::memory_order_acquire);
    if (head - tail > mask_) return false;
    slots_[head & mask_] = item;
    head_.store(head + 1, std::memory_order_release);
    return true;
  }
  void count_drop() noexcept { dropped_.fetch_add(1, std::memory_order_relaxed); }

  /// Consumer side. False when the ring is empty.
  bool pop(T& out) noexcept {
    const std::size_t tail = tail_.load(std::memory_order_relaxed);
    const std::size_t head = head_.load(std::memory_order_acquire);
    if (tail == head) return false;
    out = slots_[tail & mask_];
    tail_.store(tail + 1, std::memory_order_release);
    return true;
  }

  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }

 private:
  std::unique_ptr<T[]> slots_;
  std::size_t mask_ = 0;
  alignas(64) std::atomic<std::size_t> head_{0};
  alignas(64) std::atomic<std::size_t> tail_{0};
  alignas(64) std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace sketchbot::core
