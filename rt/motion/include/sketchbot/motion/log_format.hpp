// The execution log: one row per loop cycle, the same columns for the writer (sketchd's log
// thread) and every reader (sketch-render). docs/sketchd.md lists the columns.
//
//   t_s, phase, stroke, pen_down, status,
//   q_ref_<joint>..., q_<joint>..., effort_<joint>...   (the config's joints, in its order)
//   ref_x_m, ref_y_m, ref_z_m, meas_x_m, meas_y_m, meas_z_m   (table frame)
//   cycle   (the loop's cycle number, 0 first: a log with a gap in it has lost rows)
//
// format_log_row writes into a caller-owned buffer and allocates nothing; the reader finds
// the columns by name in the header, so readers survive added columns.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"

namespace sketchbot::motion {

/// Where the controller is in a drawing.
enum class Phase : std::uint8_t {
  approach,
  draw,
  ret,
  stop_lift,
  stop_hold,
  rest,
  finished,
  pause,
  probe,
  change  ///< a pen change or a refill: parked, waiting for the operator
};
const char* to_string(Phase p) noexcept;
/// The phase a log names ("approach", "draw", "return", "stop-lift", "stop-hold", "rest",
/// "finished", "pause", "probe").
bool parse_phase(std::string_view s, Phase& p) noexcept;

/// The backend's status in a logged cycle (the HAL's ok / degraded / fault).
enum class LinkStatus : std::uint8_t { ok, degraded, fault };
const char* to_string(LinkStatus s) noexcept;
bool parse_link_status(std::string_view s, LinkStatus& out) noexcept;

/// One log sample (the loop fills it, a non-real-time thread writes it).
struct LogRecord {
  std::uint64_t cycle = 0;  ///< the loop's cycle number (the loop sets it)
  double t_s = 0;
  std::int32_t stroke = -1;
  std::uint8_t pen_down = 0;
  Phase phase = Phase::approach;
  LinkStatus status = LinkStatus::ok;
  std::array<double, kMaxJoints> q_ref{};
  std::array<double, kMaxJoints> q{};
  std::array<double, kMaxJoints> effort{};
  std::array<double, 3> p_ref_m{};   ///< reference pen position, table frame
  std::array<double, 3> p_meas_m{};  ///< FK of the measured joints, table frame
  /// The hottest joint as the backend measures it (-1: not measured), its temperature status
  /// and °C (JointState::hottest_*).
  std::int8_t hot_joint = -1;
  std::uint8_t hot_status = 0;
  double hot_c = 0;
  /// The robot's button this cycle (RobotButton): 0 none, 1 a press (pause or go on), 2 a
  /// long press (the controlled stop). Column "button" (absent in older logs: 0).
  std::uint8_t button = 0;
};

/// The drawing's time left as a person reads it: the planned total, less the controller time
/// that went by drawing. The rows of a pause or of a pen change (its parking and waiting) do
/// not count down; the pause's slowing and speeding ramps do (a fraction of a second each).
class TimeLeft {
 public:
  void observe(const LogRecord& r) noexcept {
    if (have_ && (r.phase == Phase::pause || r.phase == Phase::change)) held_s_ += r.t_s - prev_s_;
    prev_s_ = r.t_s;
    have_ = true;
  }
  /// Controller time spent paused or parked so far.
  [[nodiscard]] double held_s() const noexcept { return held_s_; }
  [[nodiscard]] double left_s(double total_s, double t_s) const noexcept {
    const double left = total_s + held_s_ - t_s;
    return left > 0 ? left : 0.0;
  }
  /// The share of the drawing done, 0..1.
  [[nodiscard]] double done(double total_s, double t_s) const noexcept {
    if (!(total_s > 0)) return 0;
    const double d = (t_s - held_s_) / total_s;
    return d < 0 ? 0.0 : d > 1 ? 1.0 : d;
  }

 private:
  double held_s_ = 0, prev_s_ = 0;
  bool have_ = false;
};

/// The header line (with its newline) for these joints.
std::string log_header(std::span<const std::string> joint_names);

/// Longest row format_log_row writes for kMaxJoints joints, newline and NUL included.
inline constexpr std::size_t kMaxLogRowChars = 64 + 3 * kMaxJoints * 24 + 6 * 24 + 24 + 48;

/// One row with its newline into `buf` for the first `joints` joints. Returns the characters
/// written (without the NUL), or 0 when it did not fit. No allocation.
std::size_t format_log_row(const LogRecord& r, std::size_t joints, char* buf,
                           std::size_t size) noexcept;

/// Which column holds what, from a header line.
struct LogLayout {
  std::size_t columns = 0;
  std::vector<std::string> joints;  ///< from the q_ref_<name> columns, in order
  // Column indices; npos when absent.
  static constexpr std::size_t npos = static_cast<std::size_t>(-1);
  std::size_t t = npos, phase = npos, stroke = npos, pen_down = npos, status = npos;
  std::size_t cycle = npos;   ///< optional (logs before it had no cycle column)
  std::size_t button = npos;  ///< optional (logs before it had none)
  std::array<std::size_t, 3> ref{npos, npos, npos}, meas{npos, npos, npos};
  std::vector<std::size_t> q_ref, q, effort;  ///< per joint; npos when absent
};

/// The layout of a header; an error (a column the reader needs is missing: t_s, phase, stroke,
/// pen_down, ref_*_m, meas_*_m) is reported at line 1.
bool parse_log_header(std::string_view line, LogLayout& layout, config::Diagnostics& diag);

/// One data row into `r`. Errors name line_no and the field's column: a field count other
/// than the header's, a number that is not finite, an unknown phase or status.
bool parse_log_row(const LogLayout& layout, std::string_view line, int line_no, LogRecord& r,
                   config::Diagnostics& diag);

}  // namespace sketchbot::motion
