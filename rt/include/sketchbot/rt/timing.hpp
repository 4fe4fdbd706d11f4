// Loop timing statistics: preallocated histograms with 1 µs bins (PX4 perf-counter style:
// allocated at start-up, O(1) per cycle, printed elsewhere), min / avg / max / percentiles,
// overruns, and a cyclictest-like summary.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/hal/backend.hpp"

namespace sketchbot::rt {

class Histogram {
 public:
  /// Bins of 1 µs from 0 to max_us; larger values land in an overflow bin (and max).
  explicit Histogram(std::size_t max_us = 20000) : bins_(max_us + 1, 0) {}

  void add(std::int64_t ns) noexcept {
    const std::int64_t us = ns < 0 ? 0 : ns / 1000;
    const std::size_t bin = static_cast<std::size_t>(us) < bins_.size() - 1
                                ? static_cast<std::size_t>(us)
                                : bins_.size() - 1;
    ++bins_[bin];
    ++count_;
    sum_ns_ += ns;
    if (count_ == 1 || ns < min_ns_) min_ns_ = ns;
    if (count_ == 1 || ns > max_ns_) max_ns_ = ns;
  }
  [[nodiscard]] std::uint64_t count() const noexcept { return count_; }
  [[nodiscard]] std::int64_t min_ns() const noexcept { return min_ns_; }
  [[nodiscard]] std::int64_t max_ns() const noexcept { return max_ns_; }
  [[nodiscard]] double avg_ns() const noexcept {
    return count_ == 0 ? 0.0 : static_cast<double>(sum_ns_) / static_cast<double>(count_);
  }
  /// The bin (µs) below which fraction p of the samples lie (p in 0..1); its upper edge.
  [[nodiscard]] double percentile_us(double p) const noexcept;
  [[nodiscard]] std::uint64_t overflow() const noexcept { return bins_.back(); }
  /// The counts: bin i holds [i, i + 1) µs; the last bin is the overflow.
  [[nodiscard]] const std::vector<std::uint64_t>& bins() const noexcept { return bins_; }

 private:
  std::vector<std::uint64_t> bins_;
  std::uint64_t count_ = 0;
  std::int64_t sum_ns_ = 0;
  std::int64_t min_ns_ = 0;
  std::int64_t max_ns_ = 0;
};

struct LoopTiming {
  Histogram wake_latency;   ///< wake-up time − deadline
  Histogram compute;        ///< wake-up → commands written
  Histogram tick_interval;  ///< hardware pacing: time between the device's ticks
  std::uint64_t cycles = 0;
  std::uint64_t overruns = 0;      ///< cycles that ended after the next deadline
  std::uint64_t missed_slots = 0;  ///< deadlines skipped to stay on the grid
  std::int64_t period_ns = 10'000'000;
  hal::Pacing pacing = hal::Pacing::sleep;

  /// cyclictest-like lines: "T: 0 ... C: cycles Min: Act: Avg: Max:" plus percentiles.
  [[nodiscard]] std::string summary() const;
  [[nodiscard]] std::string json() const;
  /// The same members into an object the caller has open (sketchd's stats add their own).
  void write_json(JsonWriter& w) const;
  /// "real", "virtual" or "hardware" (the device's tick).
  [[nodiscard]] const char* clock_name() const noexcept;
};

}  // namespace sketchbot::rt
