// LoLA's transport: a client of a Unix-domain stream socket (/tmp/robocup on the robot).
//
// LoLA sends one 896-byte sensor map per 12 ms cycle and never frames them otherwise, so the
// client cuts the stream into 896-byte packets. It always drains the socket: a client that
// stops reading fills LoLA's send buffer and is ignored until it reconnects. When several
// packets are waiting (the client was late), only the newest is used and the others are
// counted as stale. Everything after open() is real-time safe: no allocation; the only
// syscalls are the socket's own (connect, ppoll, recv, send), all non-blocking except ppoll's
// bounded wait.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/lola_codec.hpp"

namespace sketchbot::hal::nao {

class LolaSocket {
 public:
  enum class Wait : std::uint8_t {
    packet,        ///< a complete packet is in packet()
    timeout,       ///< the deadline passed without one
    disconnected,  ///< the peer closed the socket (or it failed); reconnect with connect()
  };

  explicit LolaSocket(std::string path) : path_(std::move(path)) {}
  ~LolaSocket();
  LolaSocket(const LolaSocket&) = delete;
  LolaSocket& operator=(const LolaSocket&) = delete;

  /// One non-blocking connection attempt; true when connected. Real-time safe.
  bool connect() noexcept;
  void disconnect() noexcept;
  [[nodiscard]] bool connected() const noexcept { return fd_ >= 0; }
  /// The reason of the last failed connect or of a disconnect (errno), 0 when none.
  [[nodiscard]] int last_errno() const noexcept { return errno_; }

  /// Waits until a complete packet has arrived or `deadline_ns` (on `clock`) passes.
  Wait wait_packet(Clock& clock, std::int64_t deadline_ns) noexcept;
  /// The newest complete packet (kLolaSensorPacketSize bytes), valid after Wait::packet.
  [[nodiscard]] const std::uint8_t* packet() const noexcept { return packet_.data(); }

  /// Sends `n` bytes without blocking. A part the socket did not take is kept and sent first
  /// next time (the reply is a stream). False when the socket is gone or still full.
  bool send(const std::uint8_t* data, std::size_t n) noexcept;

  [[nodiscard]] std::uint64_t packets() const noexcept { return packets_; }
  [[nodiscard]] std::uint64_t stale() const noexcept { return stale_; }
  [[nodiscard]] std::uint64_t send_blocked() const noexcept { return send_blocked_; }
  [[nodiscard]] const std::string& path() const noexcept { return path_; }

 private:
  bool flush_pending() noexcept;
  bool drain() noexcept;  // false: disconnected

  std::string path_;
  int fd_ = -1;
  int errno_ = 0;
  std::array<std::uint8_t, 8 * kLolaSensorPacketSize> rx_{};
  std::size_t rx_len_ = 0;
  std::array<std::uint8_t, kLolaSensorPacketSize> packet_{};
  bool have_packet_ = false;
  std::array<std::uint8_t, 2 * kLolaActuatorPacketSize> pending_{};
  std::size_t pending_len_ = 0;
  std::uint64_t packets_ = 0, stale_ = 0, send_blocked_ = 0;
};

}  // namespace sketchbot::hal::nao
