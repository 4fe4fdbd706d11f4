#include "sketchbot/rt/log_writer.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>

namespace sketchbot::rt {

double TrackingStats::rms_m() const {
  return pen_down_samples == 0 ? 0.0 : std::sqrt(sum_sq_m2 / static_cast<double>(pen_down_samples));
}

bool LogWriter::open(const std::string& path, bool progress, int strokes, double total_s,
                     std::string& error) {
  path_ = path;
  progress_ = progress;
  strokes_ = strokes;
  total_s_ = total_s;
  if (!path.empty()) {
    file_ = std::fopen((path + ".tmp").c_str(), "w");
    if (file_ == nullptr) {
      error = path + ": cannot create the log";
      return false;
    }
    std::string head = "t_s,phase,stroke,pen_down,status";
    for (const char* what : {"q_ref_", "q_", "effort_"}) {
      for (const std::string& n : names_) head += std::string(",") + what + n;
    }
    head += ",ref_x_m,ref_y_m,ref_z_m,meas_x_m,meas_y_m,meas_z_m\n";
    std::fputs(head.c_str(), file_);
  }
  stop_ = false;
  open_ = true;
  thread_ = std::thread([this] {
    while (!stop_.load(std::memory_order_acquire)) {
      drain();
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  return true;
}

void LogWriter::drain() {
  LogRecord r;
  char buf[96];
  while (ring_.pop(r)) {
    ++written_;
    if (r.pen_down != 0) {
      double sq = 0;
      for (std::size_t k = 0; k < 3; ++k) {
        const double d = r.p_ref_m[k] - r.p_meas_m[k];
        tracking_.sum_sq_axis[k] += d * d;
        sq += d * d;
      }
      ++tracking_.pen_down_samples;
      tracking_.sum_sq_m2 += sq;
      tracking_.max_m = std::max(tracking_.max_m, std::sqrt(sq));
    }
    if (file_ != nullptr) {
      std::fprintf(file_, "%.4f,%s,%d,%d,%s", r.t_s, to_string(r.phase), r.stroke, r.pen_down,
                   hal::to_string(r.status).data());
      for (const auto* arr : {&r.q_ref, &r.q, &r.effort}) {
        for (std::size_t i = 0; i < names_.size(); ++i) {
          std::snprintf(buf, sizeof buf, ",%.6f", (*arr)[i]);
          std::fputs(buf, file_);
        }
      }
      if (std::fprintf(file_, ",%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", r.p_ref_m[0], r.p_ref_m[1],
                       r.p_ref_m[2], r.p_meas_m[0], r.p_meas_m[1], r.p_meas_m[2]) < 0) {
        failed_ = true;
      }
    }
    if (progress_ && r.t_s - last_progress_t_ >= 0.25) {
      last_progress_t_ = r.t_s;
      const double pct = total_s_ > 0 ? 100.0 * r.t_s / total_s_ : 0;
      std::fprintf(stderr, "\rsketchd: %-9s stroke %d/%d  %5.1f %%  ETA %6.1f s ",
                   to_string(r.phase), r.stroke + 1, strokes_, pct > 100 ? 100.0 : pct,
                   total_s_ > r.t_s ? total_s_ - r.t_s : 0.0);
    }
  }
}

bool LogWriter::close() {
  if (!open_) return !failed_;
  stop_.store(true, std::memory_order_release);
  if (thread_.joinable()) thread_.join();
  drain();
  if (progress_) std::fputc('\n', stderr);
  open_ = false;
  if (file_ != nullptr) {
    if (std::fclose(file_) != 0) failed_ = true;
    file_ = nullptr;
    if (!failed_ && std::rename((path_ + ".tmp").c_str(), path_.c_str()) != 0) failed_ = true;
  }
  return !failed_;
}

}  // namespace sketchbot::rt
