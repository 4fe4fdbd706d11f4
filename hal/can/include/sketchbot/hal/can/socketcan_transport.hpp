// A SocketCAN raw socket (CAN_RAW) bound to one interface: can0 on a robot, vcan0 in tests.
//
// open() (start-up) binds by interface name, installs CAN_RAW_FILTER for the ids the caller
// wants, sets the error-frame mask (bus-off, restarts, controller state, ACK, ...), asks for
// receive timestamps (SO_TIMESTAMP) and the kernel's drop counter (SO_RXQ_OVFL). Loopback
// stays on (a vcan peer in another process sees our frames), own frames are not received.
// send() is non-blocking: ENOBUFS / EAGAIN come back as TxStatus::would_block at once, never a
// spin. receive() waits with ppoll up to its timeout, retrying EINTR within the deadline.
#pragma once

#include <span>
#include <string>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/can/transport.hpp"

namespace sketchbot::hal::can {

/// The error classes a backend wants: bus-off, restarted, controller problems, no ACK,
/// TX timeout, transceiver. (Bus-error and lost-arbitration frames can flood; not asked for.)
inline constexpr std::uint32_t kDefaultErrorMask = CAN_ERR_BUSOFF | CAN_ERR_RESTARTED |
                                                   CAN_ERR_CRTL | CAN_ERR_ACK | CAN_ERR_TX_TIMEOUT |
                                                   CAN_ERR_TRX;

class SocketCanTransport final : public Transport {
 public:
  SocketCanTransport() = default;
  ~SocketCanTransport() override;
  SocketCanTransport(const SocketCanTransport&) = delete;
  SocketCanTransport& operator=(const SocketCanTransport&) = delete;

  /// Opens and binds. Empty filters receive every frame; error_mask 0 receives no error
  /// frames. The message names the interface and says what to do (e.g. how to create vcan0,
  /// or that the kernel has no CAN at all).
  Result<> open(const std::string& iface, std::span<const Filter> filters,
                std::uint32_t error_mask = kDefaultErrorMask);
  void close() noexcept;
  [[nodiscard]] bool is_open() const noexcept { return fd_ >= 0; }

  [[nodiscard]] std::string_view name() const noexcept override { return iface_; }
  TxStatus send(const Frame& f) noexcept override;
  RxStatus receive(RxFrame& out, std::int64_t timeout_ns) noexcept override;
  [[nodiscard]] const TransportStats& stats() const noexcept override { return stats_; }

 private:
  int fd_ = -1;
  std::string iface_;
  TransportStats stats_;
};

}  // namespace sketchbot::hal::can
