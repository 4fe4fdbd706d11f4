// The controller's log: a non-real-time thread empties the loop's SPSC ring into a CSV file
// in the motion library's log format (written to FILE.tmp, renamed to FILE when closed), keeps
// the tracking-error statistics of what it wrote, and draws a progress line on a terminal.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/rt/controller.hpp"

namespace sketchbot::rt {

struct TrackingStats {
  std::uint64_t pen_down_samples = 0;
  double sum_sq_m2 = 0;  ///< Σ |p_ref − p_meas|² over pen-down samples
  double max_m = 0;
  std::array<double, 3> sum_sq_axis{};  ///< per axis, table frame
  [[nodiscard]] double rms_m() const;
};

class LogWriter {
 public:
  LogWriter(core::SpscRing<LogRecord>& ring, std::vector<std::string> joint_names)
      : ring_(ring), names_(std::move(joint_names)) {}
  ~LogWriter() { close(); }

  /// `path` may be empty (no file; statistics and progress only). `progress` draws a line on
  /// stderr (for terminals) with stroke k/n, percent of path time and the ETA.
  Result<> open(const std::string& path, bool progress, int strokes, double total_s);
  /// Drains what is left, closes and renames the file. False when writing failed.
  bool close();
  [[nodiscard]] const TrackingStats& tracking() const { return tracking_; }
  [[nodiscard]] std::uint64_t written() const { return written_; }

 private:
  void drain();
  core::SpscRing<LogRecord>& ring_;
  std::vector<std::string> names_;
  std::string path_;
  std::FILE* file_ = nullptr;
  std::thread thread_;
  std::atomic<bool> stop_{false};
  bool progress_ = false;
  bool failed_ = false;
  int strokes_ = 0;
  double total_s_ = 0;
  double last_progress_t_ = -1;
  TrackingStats tracking_;
  std::uint64_t written_ = 0;
  bool open_ = false;
};

}  // namespace sketchbot::rt
