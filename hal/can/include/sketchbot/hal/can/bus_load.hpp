// Classic CAN frame length on the wire, bit for bit, and a per-cycle bus-load meter.
//
// frame_bits() builds the frame's bit stream (SOF, arbitration, control, data, CRC-15),
// counts the stuff bits the transmitter inserts (a complement after five equal bits), and
// adds the 13 bits that are never stuffed (CRC delimiter, ACK slot and delimiter, 7 EOF,
// 3 interframe space). Bounds: standard 47 + 8n .. 55 + 10n, extended 67 + 8n .. 80 + 10n
// (can-protocols.md §5). Real-time safe.
#pragma once

#include <cstdint>

#include "sketchbot/hal/can/frame.hpp"

namespace sketchbot::hal::can {

/// Bits the frame occupies on the bus, stuff bits and interframe space included.
[[nodiscard]] int frame_bits(const Frame& f) noexcept;

/// Sums frame_bits() of every frame in a cycle; end_cycle() closes the cycle.
class BusLoadMeter {
 public:
  BusLoadMeter() = default;
  BusLoadMeter(double bitrate_bit_s, double period_s) noexcept
      : capacity_bits_(bitrate_bit_s * period_s) {}

  void add(const Frame& f) noexcept { bits_ += frame_bits(f); }
  void end_cycle() noexcept {
    last_bits_ = bits_;
    if (bits_ > max_bits_) max_bits_ = bits_;
    total_bits_ += static_cast<std::uint64_t>(bits_);
    ++cycles_;
    bits_ = 0;
  }

  [[nodiscard]] int last_bits() const noexcept { return last_bits_; }
  [[nodiscard]] int max_bits() const noexcept { return max_bits_; }
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_; }
  [[nodiscard]] double mean_bits() const noexcept {
    return cycles_ == 0 ? 0.0 : static_cast<double>(total_bits_) / static_cast<double>(cycles_);
  }
  /// Load in percent of the bus's capacity per cycle (bitrate × period).
  [[nodiscard]] double last_percent() const noexcept { return percent(last_bits_); }
  [[nodiscard]] double max_percent() const noexcept { return percent(max_bits_); }
  [[nodiscard]] double mean_percent() const noexcept { return percent(mean_bits()); }

 private:
  [[nodiscard]] double percent(double bits) const noexcept {
    return capacity_bits_ > 0 ? 100.0 * bits / capacity_bits_ : 0.0;
  }
  double capacity_bits_ = 0;
  int bits_ = 0;
  int last_bits_ = 0;
  int max_bits_ = 0;
  std::uint64_t total_bits_ = 0;
  std::uint64_t cycles_ = 0;
};

}  // namespace sketchbot::hal::can
