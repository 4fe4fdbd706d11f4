// What a sketchd run came to, as one typed value: the loop's timing, how it ended, the
// tracking, the touch-off, how far the drawing got (what --resume continues from), the log
// and the backend's counters. sketchd writes it (`--stats`, to_json); --resume, sketch-render
// and the tests read it back (parse, load), every error naming the file, line and column.
// docs/sketchd.md has the format. Start-up and shutdown code (allocates).
#pragma once

#include <cstdint>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/rt/timing.hpp"

namespace sketchbot::rt {

/// One timing histogram's summary, in µs (the percentiles are 1 µs bins' upper edges).
struct HistogramFigures {
  std::uint64_t count = 0;
  double min_us = 0, avg_us = 0, p50_us = 0, p99_us = 0, p999_us = 0, max_us = 0;
  std::uint64_t overflow = 0;  ///< samples above the histogram's range
  static HistogramFigures of(const Histogram& h);
};

/// The loop's timing (LoopTiming's figures, without its bins).
struct TimingFigures {
  std::uint64_t cycles = 0;
  double period_ms = 0;
  std::string clock;  ///< "real", "virtual" or "hardware"
  std::uint64_t overruns = 0, missed_slots = 0;
  HistogramFigures wake_latency;
  std::optional<HistogramFigures> tick_interval;  ///< hardware pacing only
  HistogramFigures compute;
  static TimingFigures of(const LoopTiming& t);
  /// The members into an object the caller has open.
  void write_json(JsonWriter& w) const;
};

/// The hottest driven joint over the run (backends that report temperatures).
struct TemperatureFigures {
  std::string hottest_joint;
  double max_c = 0;
  int max_status = 0;
  std::optional<double> first_hot_s;  ///< when a joint first reached status 2
};

struct TouchOffPoint {
  double x_m = 0, y_m = 0;
  bool contact = false;
  double z_m = 0;             ///< the contact's height (or the lowest reached)
  double free_air_lag_m = 0;  ///< the descent's tracking lag before the paper
};

struct TouchOffFigures {
  double configured_height_m = 0;
  std::vector<TouchOffPoint> points;
  std::optional<double> height_m;  ///< the mean, when every point found the paper
};

/// How far the drawing got, in the original plan's numbers.
struct ProgressFigures {
  std::string plan_hash, config_hash;  ///< of the files it ran (resume checks them)
  int strokes = 0;                     ///< the plan's
  int completed_strokes = 0;           ///< strokes [0, completed_strokes) drawn whole
  bool finished = false;
  struct InStroke {
    int stroke = 0;  ///< the stroke the pen left (= completed_strokes)
    int point = 0;   ///< the piece it was on starts at this point
    double x_m = 0, y_m = 0;
  };
  std::optional<InStroke> in_stroke;
  double paused_s = 0;
  int pauses = 0;
  /// Pen changes and refills begun, how much later they made the drawing end, and whether
  /// it stopped in one (the next stroke wants the new pen). Optional in the file (0, false).
  int changes = 0;
  double changed_s = 0;
  bool stopped_at_change = false;
  bool dry_run = false;
  int resumed_from_stroke = 0;
};

struct BackendFigures {
  std::string name, pacing;
  std::string fault;  ///< "" without one
  std::vector<std::pair<std::string, double>> counters;
  /// A counter by name, or nullopt.
  [[nodiscard]] std::optional<double> counter(std::string_view key) const;
};

struct RunStats {
  TimingFigures timing;
  std::string reason;  ///< rt::to_string(StopReason)
  int exit_code = 0;
  double startup_gap_ms = 0;
  double tracking_rms_mm = 0, tracking_max_mm = 0;  ///< NaN when nothing was drawn
  std::optional<TemperatureFigures> temperature;
  std::optional<TouchOffFigures> touch_off;
  std::optional<ProgressFigures> progress;  ///< every run but a touch-off
  std::uint64_t log_dropped = 0, log_rows = 0;
  std::string log_writer;  ///< where the log's thread ran
  bool deactivated = true;
  BackendFigures backend;
  std::string config, plan;  ///< the files, as given

  /// The stats file's text (one JSON object, broken into lines for people, and a newline).
  [[nodiscard]] std::string to_json() const;
  /// Reads stats text; `name` is the file the messages name (with line and column). Unknown
  /// keys are refused, as in a set-up: a stats file of another version says so.
  static Result<RunStats> parse(std::string_view text, const std::string& name);
  static Result<RunStats> load(const std::string& path);
};

}  // namespace sketchbot::rt
