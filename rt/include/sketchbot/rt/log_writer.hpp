// The controller's log: a non-real-time thread empties the loop's SPSC ring into a CSV file
// in the motion library's log format (written to FILE.tmp, renamed to FILE when closed), keeps
// the tracking-error statistics of what it wrote, and draws a progress line on a terminal.
// The thread never competes with the loop: it is created with normal scheduling (SCHED_OTHER,
// not the loop's inherited SCHED_FIFO) and, when the loop is pinned and there is another CPU,
// on the CPUs other than the loop's.
#pragma once

#include <pthread.h>
#include <sched.h>

#include <atomic>
#include <cstdio>
#include <functional>
#include <string>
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

/// The hottest joint the log saw (backends that measure temperature, the NAO's).
struct ThermalStats {
  int joint = -1;  ///< config index; -1: no temperature measured
  int max_status = 0;
  double max_c = 0;
  double first_hot_t_s = -1;  ///< when a joint first reached status 1 (-1: never)
};

class LogWriter {
 public:
  LogWriter(core::SpscRing<LogRecord>& ring, std::vector<std::string> joint_names)
      : ring_(ring), names_(std::move(joint_names)) {}
  ~LogWriter() { close(); }

  /// `path` may be empty (no file; statistics and progress only). `progress` draws a line on
  /// stderr (for terminals) with stroke k/n, percent of path time and the ETA.
  /// `loop_cpu` is the CPU the loop is pinned to (-1: not pinned).
  Result<> open(const std::string& path, bool progress, int strokes, double total_s,
                int loop_cpu = -1);
  /// Drains what is left, closes and renames the file. False when writing failed.
  bool close();
  /// Stops the thread and removes the unfinished file (a run that never started): nothing
  /// half-written is left.
  void discard();
  /// The path time the progress line's percent and ETA count against (opened before it is
  /// known: the log is opened before the backend is activated).
  void set_total(double total_s) noexcept { total_s_.store(total_s, std::memory_order_relaxed); }
  /// Called on the writer's thread with every record it takes from the ring, in order (set
  /// before open()): what the loop already publishes, for a reader outside it (sketchd --view).
  void set_observer(std::function<void(const LogRecord&)> f) { observer_ = std::move(f); }
  /// The progress line names each stroke's pen (one label per stroke; empty: it does not),
  /// and at a pen change the pen wanted next. Before open().
  void set_stroke_pens(std::vector<std::string> labels) { stroke_pens_ = std::move(labels); }
  [[nodiscard]] const std::function<void(const LogRecord&)>& observer() const { return observer_; }
  [[nodiscard]] const TrackingStats& tracking() const { return tracking_; }
  /// After close(): the hottest joint. While drawing, the writer warns on stderr the first time
  /// a joint reaches temperature status 1 (hot: the robot starts cutting its stiffness) and
  /// again at 2, so the person at the robot can let the arm rest before it is cut by 30 %.
  [[nodiscard]] const ThermalStats& thermal() const { return thermal_; }
  [[nodiscard]] std::uint64_t written() const { return written_; }
  /// Where the thread runs, e.g. "SCHED_OTHER on CPUs 0, 2-3" (for the start-up report).
  [[nodiscard]] const std::string& placement() const { return placement_; }
  /// The thread's scheduling policy and CPU set as the kernel has them (while open).
  [[nodiscard]] bool thread_scheduling(int& policy, cpu_set_t& cpus) const;

 private:
  void drain();
  void stop_thread();  // asks the thread to stop and joins it
  static void* thread_main(void* self);
  core::SpscRing<LogRecord>& ring_;
  std::vector<std::string> names_;
  ThermalStats thermal_;
  std::string path_;
  std::FILE* file_ = nullptr;
  pthread_t thread_{};
  bool thread_started_ = false;
  std::string placement_;
  std::atomic<bool> stop_{false};
  bool progress_ = false;
  bool failed_ = false;
  int strokes_ = 0;
  std::atomic<double> total_s_{0};
  double last_progress_t_ = -1;
  motion::TimeLeft left_;
  std::vector<std::string> stroke_pens_;
  TrackingStats tracking_;
  std::function<void(const LogRecord&)> observer_;
  std::uint64_t written_ = 0;
  bool open_ = false;
};

}  // namespace sketchbot::rt
