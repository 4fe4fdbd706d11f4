// Records CAN traffic in candump log format (candump.hpp), off the hard loop.
//
// The loop side (record(), or a RecordingTransport around any transport) pushes into a
// preallocated single-producer/single-consumer ring and never blocks; a writer thread drains
// it to the file. A full ring drops the record and counts it (dropped()); the log then says
// so in its last line's place: close() reports the count. Lines carry the direction suffix
// (" T" sent, " R" received), as candump -x and python-can write it.
#pragma once

#include <atomic>
#include <cstdio>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/hal/can/transport.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::can {

struct TrafficRecord {
  std::int64_t stamp_ns = 0;
  Frame frame{};
  char direction = 0;  ///< 'T' or 'R'
};

class CandumpRecorder {
 public:
  explicit CandumpRecorder(std::size_t capacity = 16384) : ring_(capacity) {}
  ~CandumpRecorder();
  CandumpRecorder(const CandumpRecorder&) = delete;
  CandumpRecorder& operator=(const CandumpRecorder&) = delete;

  /// Start-up: creates (truncates) the file and starts the writer thread.
  Result<> open(const std::string& path, std::string_view iface);
  /// Real-time safe. False when the ring was full (the record is lost and counted).
  bool record(const Frame& f, std::int64_t stamp_ns, char direction) noexcept {
    return ring_.push(TrafficRecord{stamp_ns, f, direction});
  }
  /// Stops the writer after it wrote everything recorded so far; false if writing failed.
  bool close();
  [[nodiscard]] std::uint64_t dropped() const noexcept { return ring_.dropped(); }
  [[nodiscard]] std::uint64_t written() const noexcept { return written_.load(); }

 private:
  void drain(bool final);
  core::SpscRing<TrafficRecord> ring_;
  std::FILE* file_ = nullptr;
  std::vector<char> file_buffer_;  ///< stdio's buffer, allocated at open (not at the first write)
  char iface_[16] = {};
  std::thread writer_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> written_{0};
  bool write_failed_ = false;
};

/// A transport that records what passes through it; same behaviour as the one it wraps.
class RecordingTransport final : public Transport {
 public:
  RecordingTransport(Transport& inner, CandumpRecorder& recorder, const Clock& clock) noexcept
      : inner_(inner), recorder_(recorder), clock_(clock) {}
  [[nodiscard]] std::string_view name() const noexcept override { return inner_.name(); }
  TxStatus send(const Frame& f) noexcept override {
    const TxStatus s = inner_.send(f);
    if (s == TxStatus::ok) recorder_.record(f, clock_.now_ns(), 'T');
    return s;
  }
  RxStatus receive(RxFrame& out, std::int64_t timeout_ns) noexcept override {
    const RxStatus s = inner_.receive(out, timeout_ns);
    if (s == RxStatus::frame) recorder_.record(out.frame, clock_.now_ns(), 'R');
    return s;
  }
  [[nodiscard]] const TransportStats& stats() const noexcept override { return inner_.stats(); }

 private:
  Transport& inner_;
  CandumpRecorder& recorder_;
  const Clock& clock_;
};

}  // namespace sketchbot::hal::can
