// The execution log read back (sketch-render): each row checked against the plan, the executed
// lines, the tracking error, the time per phase, the gaps and the hops (run_report.hpp).
#include <algorithm>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

#include "sketchbot/motion/log_format.hpp"
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/vision/run_report.hpp"

namespace sketchbot::vision {

namespace {

double point_segment(const std::array<double, 2>& p, const std::array<double, 2>& a,
                     const std::array<double, 2>& b) {
  const double dx = b[0] - a[0], dy = b[1] - a[1];
  const double l2 = dx * dx + dy * dy;
  double t = l2 > 0 ? ((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / l2 : 0;
  t = std::clamp(t, 0.0, 1.0);
  return std::hypot(p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
}

double polyline_distance(const std::array<double, 2>& p, const motion::Stroke& s) {
  double best = std::numeric_limits<double>::infinity();
  const auto& q = s.points_m;
  if (q.size() == 1) return std::hypot(p[0] - q[0][0], p[1] - q[0][1]);
  for (std::size_t i = 1; i < q.size(); ++i)
    best = std::min(best, point_segment(p, q[i - 1], q[i]));
  return best;
}

// Length of a measured path, resampled: a point counts once it is `step` from the last one
// counted (encoder quantisation makes the raw samples zigzag and would add length), and the end.
double length(const std::vector<std::array<double, 2>>& l, double step = 0.001) {
  if (l.size() < 2) return 0;
  double s = 0;
  std::array<double, 2> at = l.front();
  for (std::size_t i = 1; i < l.size(); ++i) {
    const double d = std::hypot(l[i][0] - at[0], l[i][1] - at[1]);
    if (d >= step || i + 1 == l.size()) {
      s += d;
      at = l[i];
    }
  }
  return s;
}

}  // namespace

std::optional<RunReport> read_run_log(const std::string& path, const motion::Plan& plan,
                                      config::Diagnostics& diag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diag.error({}, "cannot open the log");
    return std::nullopt;
  }
  std::stringstream ss;
  ss << in.rdbuf();
  return parse_run_log(ss.str(), path, plan, diag);
}

namespace {

// The column (1-based) of field `index` in a log line, for messages.
int column_of(std::string_view line, std::size_t index) {
  int col = 1;
  for (std::size_t i = 0, seen = 0; i < line.size() && seen < index; ++i) {
    if (line[i] == ',') {
      ++seen;
      col = static_cast<int>(i) + 2;
    }
  }
  return col;
}

// The log's rows, one at a time, into a report: the executed lines, the tracking error, the
// time per phase, the gaps, the hops' heights.
class LogReader {
 public:
  LogReader(const std::string& path, const motion::Plan& plan, const motion::LogLayout& layout,
            config::Diagnostics& diag)
      : plan_(plan), layout_(layout), diag_(diag), stroke_seen_(plan.strokes.size(), 0) {
    r_.log_file = path;
    mf_.lowest_up_m = mf_.lowest_up_full_m = std::numeric_limits<double>::infinity();
  }

  bool row(const motion::LogRecord& row, std::string_view line, int line_no) {
    if (!check(row, line, line_no)) return false;
    // Time per phase: each row's cycle goes to its phase.
    if (have_prev_) *phase_bucket(motion::to_string(prev_phase_)) += row.t_s - prev_t_;
    times_.push_back(row.t_s);
    const bool down = row.pen_down != 0 && row.phase == motion::Phase::draw;
    if (down) {
      if (!pen_down(row, line, line_no)) return false;
    } else {
      pen_up(row);
    }
    prev_phase_ = row.phase;
    prev_t_ = row.t_s;
    have_prev_ = true;
    r_.final_phase = motion::to_string(row.phase);
    ++r_.rows;
    return true;
  }

  std::optional<RunReport> finish(int line_no);

 private:
  double* phase_bucket(std::string_view phase) {
    return phase == "approach" ? &r_.approach_s
           : phase == "draw"   ? &r_.draw_s
           : phase == "return" ? &r_.return_s
           : phase == "pause"  ? &r_.paused_s
           : phase == "change" ? &r_.change_s
                               : &r_.stop_s;
  }

  // The row belongs to this plan and follows the one before; gaps in the cycle numbers are the
  // rows the loop could not hand to the writer (a full ring on the real clock).
  bool check(const motion::LogRecord& row, std::string_view line, int line_no) {
    const int stroke = row.stroke;
    if (stroke < -1 || stroke >= static_cast<int>(plan_.strokes.size())) {
      diag_.error({line_no, column_of(line, layout_.stroke)},
                  "stroke " + std::to_string(stroke) + ", but the plan has " +
                      std::to_string(plan_.strokes.size()) + " strokes: not this plan's log");
      return false;
    }
    if (have_prev_ && row.t_s < prev_t_) {
      diag_.error({line_no, column_of(line, layout_.t)}, "time runs backwards");
      return false;
    }
    if (layout_.cycle == motion::LogLayout::npos) return true;
    r_.has_cycles = true;
    const std::uint64_t expected = have_prev_ ? prev_cycle_ + 1 : 0;
    if (have_prev_ && row.cycle <= prev_cycle_) {
      diag_.error({line_no, column_of(line, layout_.cycle)}, "the cycle number runs backwards");
      return false;
    }
    if (row.cycle != expected) {
      ++r_.log_gaps;
      r_.log_missing_cycles += row.cycle - expected;
    }
    prev_cycle_ = row.cycle;
    return true;
  }

  // A hop's lowest pen-up reference away from its ends (the pen-up reference since the last
  // pen-down row, once the pen is down again). Hops this long are full ones under the default
  // motion limits; shorter ones stay low.
  void end_hop(int next_stroke, double t) {
    if (last_down_stroke_ < 0 || next_stroke < 0) return;
    const double full_hop_m = config::MotionConfig{}.short_hop_m;
    const auto& a = plan_.strokes[static_cast<std::size_t>(last_down_stroke_)].points_m.back();
    const auto& b = plan_.strokes[static_cast<std::size_t>(next_stroke)].points_m.front();
    const double D = std::hypot(b[0] - a[0], b[1] - a[1]);
    for (const auto& p : hop_) {
      const double from_ends =
          std::min(std::hypot(p[0] - a[0], p[1] - a[1]), std::hypot(p[0] - b[0], p[1] - b[1]));
      if (from_ends <= motion::kTakeoffZoneM) continue;
      mf_.lowest_up_m = std::min(mf_.lowest_up_m, p[2] - paper_z_);
      if (D >= full_hop_m) mf_.lowest_up_full_m = std::min(mf_.lowest_up_full_m, p[2] - paper_z_);
    }
    ++mf_.hops;
    mf_.hops_s += t - last_down_t_;
  }

  bool pen_down(const motion::LogRecord& row, std::string_view line, int line_no) {
    const int stroke = row.stroke;
    const std::array<double, 2> meas{row.p_meas_m[0], row.p_meas_m[1]};
    if (stroke != cur_stroke_ && !cur_down_.empty()) {
      r_.executed_stroke.push_back(cur_stroke_);
      r_.executed.push_back(std::move(cur_down_));
      cur_down_.clear();
    }
    if (!cur_up_.empty()) {
      cur_up_.push_back(meas);
      r_.executed_up.push_back(std::move(cur_up_));
      cur_up_.clear();
    }
    cur_down_.push_back(meas);
    cur_stroke_ = stroke;
    if (stroke >= 0) {
      stroke_seen_[static_cast<std::size_t>(stroke)] = 1;
      const motion::Stroke& ps = plan_.strokes[static_cast<std::size_t>(stroke)];
      // The reference runs along the planned stroke; if not, the log is another plan's.
      const double ref_off = polyline_distance({row.p_ref_m[0], row.p_ref_m[1]}, ps);
      if (ref_off > 1e-3) {
        diag_.error({line_no, column_of(line, layout_.ref[0])},
                    "the reference is not on stroke " + std::to_string(stroke) +
                        " of the plan: not this plan's log");
        return false;
      }
      mf_.reference_off_plan_max_m = std::max(mf_.reference_off_plan_max_m, ref_off);
      if (stroke != last_down_stroke_ || !hop_.empty()) end_hop(stroke, row.t_s);
      hop_.clear();
      last_down_stroke_ = stroke;
      last_down_t_ = row.t_s;
      paper_z_ = row.p_ref_m[2];
      const double d = polyline_distance(meas, ps);
      dev_sq_ += d * d;
      r_.deviation_max_m = std::max(r_.deviation_max_m, d);
    }
    const double e[3] = {row.p_meas_m[0] - row.p_ref_m[0], row.p_meas_m[1] - row.p_ref_m[1],
                         row.p_meas_m[2] - row.p_ref_m[2]};
    for (std::size_t k = 0; k < 3; ++k) {
      sum_[k] += e[k];
      sum_sq_[k] += e[k] * e[k];
      r_.error.max_abs[k] = std::max(r_.error.max_abs[k], std::abs(e[k]));
    }
    const double xy2 = e[0] * e[0] + e[1] * e[1];
    sum_sq_xy_ += xy2;
    r_.error.max_xy = std::max(r_.error.max_xy, std::sqrt(xy2));
    ++r_.error.samples;
    return true;
  }

  void pen_up(const motion::LogRecord& row) {
    if (!cur_down_.empty()) {
      cur_up_.push_back(cur_down_.back());
      r_.executed_stroke.push_back(cur_stroke_);
      r_.executed.push_back(std::move(cur_down_));
      cur_down_.clear();
      cur_stroke_ = -2;
    }
    if (row.phase == motion::Phase::draw) {
      cur_up_.push_back({row.p_meas_m[0], row.p_meas_m[1]});
      if (last_down_stroke_ >= 0) hop_.push_back(row.p_ref_m);
    }
  }

  const motion::Plan& plan_;
  const motion::LogLayout& layout_;
  config::Diagnostics& diag_;
  RunReport r_;
  MotionFigures& mf_ = r_.motion;
  std::vector<double> times_;
  std::array<double, 3> sum_{}, sum_sq_{};
  double sum_sq_xy_ = 0, dev_sq_ = 0;
  std::vector<std::uint8_t> stroke_seen_;
  std::vector<std::array<double, 2>> cur_down_, cur_up_;
  int cur_stroke_ = -2;
  motion::Phase prev_phase_ = motion::Phase::approach;
  double prev_t_ = 0;
  std::uint64_t prev_cycle_ = 0;
  bool have_prev_ = false;
  std::vector<std::array<double, 3>> hop_;
  int last_down_stroke_ = -1;
  double last_down_t_ = 0, paper_z_ = 0;
};

std::optional<RunReport> LogReader::finish(int line_no) {
  RunReport& r = r_;
  if (!cur_down_.empty()) {
    r.executed_stroke.push_back(cur_stroke_);
    r.executed.push_back(std::move(cur_down_));
  }
  if (!std::isfinite(mf_.lowest_up_m)) mf_.lowest_up_m = std::nan("");
  if (!std::isfinite(mf_.lowest_up_full_m)) mf_.lowest_up_full_m = std::nan("");
  if (r.rows == 0) {
    diag_.error({line_no, 1}, "the log has no rows");
    return std::nullopt;
  }
  // The cycle: the median spacing of the rows.
  if (times_.size() >= 2) {
    std::vector<double> dt;
    dt.reserve(times_.size() - 1);
    for (std::size_t i = 1; i < times_.size(); ++i) dt.push_back(times_[i] - times_[i - 1]);
    std::nth_element(dt.begin(), dt.begin() + static_cast<std::ptrdiff_t>(dt.size() / 2), dt.end());
    r.period_s = dt[dt.size() / 2];
  }
  // The last row's cycle counts too.
  *phase_bucket(r.final_phase) += r.period_s;
  r.controller_time_s = times_.back() - times_.front() + r.period_s;
  for (std::uint8_t s : stroke_seen_) r.strokes_started += s;
  r.stroke_seen = std::move(stroke_seen_);
  for (const auto& l : r.executed) r.executed_down_m += length(l);
  for (const auto& l : r.executed_up) r.executed_up_m += length(l);
  const double n = static_cast<double>(r.error.samples);
  if (r.error.samples > 0) {
    for (std::size_t k = 0; k < 3; ++k) {
      r.error.mean[k] = sum_[k] / n;
      r.error.mse[k] = sum_sq_[k] / n;
      r.error.variance[k] = std::max(0.0, r.error.mse[k] - r.error.mean[k] * r.error.mean[k]);
    }
    r.error.rms_xy = std::sqrt(sum_sq_xy_ / n);
    mf_.pen_down_s = n * r.period_s;
    r.deviation_rms_m = std::sqrt(dev_sq_ / n);
  }
  return std::move(r_);
}

}  // namespace

std::optional<RunReport> parse_run_log(std::string_view text, const std::string& path,
                                       const motion::Plan& plan, config::Diagnostics& diag) {
  if (text.empty()) {
    diag.error({}, "the log is empty");
    return std::nullopt;
  }
  std::size_t pos = 0;
  int line_no = 0;
  auto next_line = [&](std::string_view& line) {
    if (pos >= text.size()) return false;
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? text.size() : nl;
    line = text.substr(pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    pos = end + 1;
    ++line_no;
    return true;
  };
  std::string_view line;
  next_line(line);
  motion::LogLayout layout;
  if (!motion::parse_log_header(line, layout, diag)) return std::nullopt;
  LogReader reader(path, plan, layout, diag);
  motion::LogRecord row;
  while (next_line(line)) {
    if (line.empty()) continue;
    if (!motion::parse_log_row(layout, line, line_no, row, diag)) return std::nullopt;
    if (!reader.row(row, line, line_no)) return std::nullopt;
  }
  return reader.finish(line_no);
}

}  // namespace sketchbot::vision
