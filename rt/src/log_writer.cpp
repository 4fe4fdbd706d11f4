#include "sketchbot/rt/log_writer.hpp"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <thread>

namespace sketchbot::rt {

double TrackingStats::rms_m() const {
  return pen_down_samples == 0 ? 0.0 : std::sqrt(sum_sq_m2 / static_cast<double>(pen_down_samples));
}

Result<> LogWriter::open(const std::string& path, bool progress, int strokes, double total_s,
                         int loop_cpu) {
  path_ = path;
  progress_ = progress;
  strokes_ = strokes;
  total_s_.store(total_s, std::memory_order_relaxed);
  if (!path.empty()) {
    file_ = std::fopen((path + ".tmp").c_str(), "w");
    if (file_ == nullptr) return fail(path + ": cannot create the log");
    std::fputs(motion::log_header(names_).c_str(), file_);
  }
  stop_ = false;
  // Normal scheduling, explicitly (a thread would inherit the loop's SCHED_FIFO), and off the
  // loop's CPU when there is another one.
  pthread_attr_t attr;
  pthread_attr_init(&attr);
  pthread_attr_setinheritsched(&attr, PTHREAD_EXPLICIT_SCHED);
  pthread_attr_setschedpolicy(&attr, SCHED_OTHER);
  sched_param none{};
  pthread_attr_setschedparam(&attr, &none);
  cpu_set_t cpus;
  CPU_ZERO(&cpus);
  const long online = sysconf(_SC_NPROCESSORS_ONLN);
  std::string list;
  for (long c = 0; c < online && c < CPU_SETSIZE; ++c) {
    if (c == loop_cpu && online > 1) continue;
    CPU_SET(static_cast<int>(c), &cpus);
    if (!list.empty()) list += ',';
    list += std::to_string(c);
  }
  if (CPU_COUNT(&cpus) > 0) pthread_attr_setaffinity_np(&attr, sizeof cpus, &cpus);
  const int e = pthread_create(&thread_, &attr, &LogWriter::thread_main, this);
  pthread_attr_destroy(&attr);
  if (e != 0) {
    if (file_ != nullptr) {
      std::fclose(file_);
      file_ = nullptr;
      std::remove((path + ".tmp").c_str());
    }
    return fail(std::string("cannot start the log writer thread: ") + std::strerror(e));
  }
  thread_started_ = true;
  placement_ = "SCHED_OTHER on CPUs " + list;
  open_ = true;
  return ok();
}

void* LogWriter::thread_main(void* self) {
  auto* w = static_cast<LogWriter*>(self);
  while (!w->stop_.load(std::memory_order_acquire)) {
    w->drain();
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return nullptr;
}

bool LogWriter::thread_scheduling(int& policy, cpu_set_t& cpus) const {
  if (!thread_started_) return false;
  sched_param p{};
  if (pthread_getschedparam(thread_, &policy, &p) != 0) return false;
  return pthread_getaffinity_np(thread_, sizeof cpus, &cpus) == 0;
}

void LogWriter::drain() {
  LogRecord r;
  char row[motion::kMaxLogRowChars];
  while (ring_.pop(r)) {
    ++written_;
    if (observer_) observer_(r);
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
    if (r.hot_joint >= 0) {
      if (r.hot_status > thermal_.max_status && r.hot_status >= 1) {
        const auto j = static_cast<std::size_t>(r.hot_joint);
        std::fprintf(stderr,
                     "%ssketchd: warning: %s is at temperature status %d (%s, %.1f °C) at %.1f s: "
                     "%s\n",
                     progress_ ? "\n" : "", j < names_.size() ? names_[j].c_str() : "a joint",
                     r.hot_status,
                     r.hot_status == 1   ? "hot"
                     : r.hot_status == 2 ? "very hot"
                                         : "critical",
                     r.hot_c, r.t_s,
                     r.hot_status == 1
                         ? "the robot starts to cut its stiffness; at status 2 the cut is over "
                           "30 %: let the arm rest between drawings"
                         : "its stiffness is cut: the drawing will sag; let the arm rest");
        if (thermal_.first_hot_t_s < 0) thermal_.first_hot_t_s = r.t_s;
      }
      if (thermal_.joint < 0 || r.hot_status > thermal_.max_status ||
          (r.hot_status == thermal_.max_status && r.hot_c > thermal_.max_c)) {
        thermal_.joint = r.hot_joint;
        thermal_.max_c = r.hot_c;
      }
      thermal_.max_status = std::max<int>(thermal_.max_status, r.hot_status);
    }
    if (file_ != nullptr) {
      const std::size_t n = motion::format_log_row(r, names_.size(), row, sizeof row);
      if (n == 0 || std::fwrite(row, 1, n, file_) != n) failed_ = true;
    }
    left_.observe(r);
    if (progress_ && r.t_s - last_progress_t_ >= 0.25) {
      last_progress_t_ = r.t_s;
      const double total = total_s_.load(std::memory_order_relaxed);
      // At a pen change: the pen the next stroke wants.
      const int pen_of = r.phase == motion::Phase::change ? r.stroke + 1 : r.stroke;
      const bool named = pen_of >= 0 && static_cast<std::size_t>(pen_of) < stroke_pens_.size();
      std::fprintf(stderr, "\rsketchd: %-9s stroke %d/%d  %5.1f %%  ETA %6.1f s%s%s ",
                   motion::to_string(r.phase), r.stroke + 1, strokes_,
                   100.0 * left_.done(total, r.t_s), left_.left_s(total, r.t_s),
                   named ? (r.phase == motion::Phase::change ? "  wants " : "  ") : "",
                   named ? stroke_pens_[static_cast<std::size_t>(pen_of)].c_str() : "");
    }
  }
}

void LogWriter::stop_thread() {
  stop_.store(true, std::memory_order_release);
  if (thread_started_) {
    pthread_join(thread_, nullptr);
    thread_started_ = false;
  }
}

void LogWriter::discard() {
  if (!open_) return;
  stop_thread();
  open_ = false;
  if (file_ != nullptr) {
    std::fclose(file_);
    file_ = nullptr;
    std::remove((path_ + ".tmp").c_str());
  }
}

bool LogWriter::close() {
  if (!open_) return !failed_;
  stop_thread();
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
