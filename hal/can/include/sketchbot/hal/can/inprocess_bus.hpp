// A CAN bus inside one process, for hosts without kernel CAN and for lock-step simulation.
//
// Endpoints attach with their filters, like raw sockets. A sent frame is delivered at once,
// within send(), to every other endpoint whose filters pass it (a sender never receives its
// own frames, as CAN_RAW's default). An endpoint either queues frames for receive() (a ring
// of fixed capacity; when full, the frame is dropped and counted in kernel_drops, like a full
// socket buffer) or hands them to its listener, which may send in turn (a simulated actuator
// answering; its frame goes on the wire after the one being delivered, so every endpoint sees
// the wire order). Error frames reach only endpoints that asked for them.
//
// Single-threaded: all endpoints of one bus are used from one thread. receive() cannot wait
// for anything (nothing else runs meanwhile), so an empty queue returns timeout at once.
#pragma once

#include <array>
#include <cstddef>
#include <memory>
#include <span>
#include <string>
#include <vector>

#include "sketchbot/hal/can/transport.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::can {

/// Receives frames synchronously instead of queueing them.
class FrameListener {
 public:
  virtual ~FrameListener() = default;
  virtual void on_frame(const RxFrame& f) noexcept = 0;
};

class InProcessBus;

class InProcessEndpoint final : public Transport {
 public:
  static constexpr std::size_t kQueueCapacity = 256;

  [[nodiscard]] std::string_view name() const noexcept override;
  TxStatus send(const Frame& f) noexcept override;
  RxStatus receive(RxFrame& out, std::int64_t timeout_ns) noexcept override;
  [[nodiscard]] const TransportStats& stats() const noexcept override { return stats_; }

  /// Frames queued and not yet received.
  [[nodiscard]] std::size_t pending() const noexcept { return count_; }

 private:
  friend class InProcessBus;
  InProcessEndpoint(InProcessBus& bus, std::vector<Filter> filters, bool errors,
                    FrameListener* listener);
  [[nodiscard]] bool accepts(const Frame& f) const noexcept;
  void deliver(const RxFrame& f) noexcept;

  InProcessBus& bus_;
  std::vector<Filter> filters_;  // fixed after attach
  bool errors_;
  FrameListener* listener_;
  std::array<RxFrame, kQueueCapacity> queue_{};
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  TransportStats stats_;
};

class InProcessBus {
 public:
  /// `clock` stamps received frames; it must outlive the bus.
  explicit InProcessBus(const Clock& clock, std::string name = "inprocess");

  /// Start-up: a new endpoint. Empty filters pass every data frame; `errors` also passes
  /// error frames. A listener gets frames synchronously instead of a queue.
  InProcessEndpoint& attach(std::span<const Filter> filters, bool errors = false,
                            FrameListener* listener = nullptr);

  [[nodiscard]] const std::string& name() const noexcept { return name_; }
  /// Frames dropped because listeners kept answering each other (beyond kMaxFramesPerSend
  /// frames caused by one send, or more than the wire holds at once).
  [[nodiscard]] std::uint64_t wire_overflows() const noexcept { return wire_overflows_; }

 private:
  friend class InProcessEndpoint;
  void broadcast(const InProcessEndpoint& from, const Frame& f) noexcept;

  struct Queued {
    const InProcessEndpoint* from;
    Frame frame;
  };
  static constexpr std::size_t kWireCapacity = 64;
  static constexpr std::size_t kMaxFramesPerSend = 1024;

  const Clock& clock_;
  std::string name_;
  std::vector<std::unique_ptr<InProcessEndpoint>> endpoints_;
  // The wire: frames sent while another is being delivered (a listener answering) wait here,
  // so every endpoint sees frames in the order they were sent, as on a real bus.
  std::array<Queued, kWireCapacity> wire_{};
  std::size_t wire_head_ = 0, wire_count_ = 0;
  bool dispatching_ = false;
  std::uint64_t wire_overflows_ = 0;
};

}  // namespace sketchbot::hal::can
