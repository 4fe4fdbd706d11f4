#include "sketchbot/hal/can/recorder.hpp"

#include <cerrno>
#include <chrono>
#include <cstring>

#include "sketchbot/hal/can/candump.hpp"

namespace sketchbot::hal::can {

CandumpRecorder::~CandumpRecorder() {
  close();
}

Result<> CandumpRecorder::open(const std::string& path, std::string_view iface) {
  close();
  file_ = std::fopen(path.c_str(), "w");
  if (file_ == nullptr) {
    return fail("CAN log '" + path + "': cannot create it: " + std::strerror(errno));
  }
  // Our own buffer: stdio would allocate one at the first write, during the run.
  file_buffer_.resize(1 << 16);
  std::setvbuf(file_, file_buffer_.data(), _IOFBF, file_buffer_.size());
  const std::size_t n = iface.size() < 15 ? iface.size() : 15;
  std::memcpy(iface_, iface.data(), n);
  iface_[n] = '\0';
  stop_ = false;
  write_failed_ = false;
  writer_ = std::thread([this] {
    while (!stop_.load(std::memory_order_acquire)) {
      drain(false);
      std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
  });
  return ok();
}

void CandumpRecorder::drain(bool final) {
  TrafficRecord r;
  CandumpEntry e;
  std::memcpy(e.iface, iface_, sizeof iface_);
  char line[128];
  while (ring_.pop(r)) {
    e.time_ns = r.stamp_ns;
    e.frame = r.frame;
    e.direction = r.direction;
    const std::size_t len = format_candump_line(e, line, sizeof line - 1);
    line[len] = '\n';
    if (std::fwrite(line, 1, len + 1, file_) != len + 1) write_failed_ = true;
    written_.fetch_add(1, std::memory_order_relaxed);
  }
  if (final && std::fflush(file_) != 0) write_failed_ = true;
}

bool CandumpRecorder::close() {
  if (file_ == nullptr) return true;
  stop_.store(true, std::memory_order_release);
  if (writer_.joinable()) writer_.join();
  drain(true);
  const bool ok = std::fclose(file_) == 0 && !write_failed_;
  file_ = nullptr;
  return ok;
}

}  // namespace sketchbot::hal::can
