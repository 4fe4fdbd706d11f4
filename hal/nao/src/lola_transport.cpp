#include "sketchbot/hal/nao/lola_transport.hpp"

#include <poll.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <ctime>

#include "sketchbot/core/rt_annotations.hpp"

namespace sketchbot::hal::nao {

LolaSocket::~LolaSocket() {
  disconnect();
}

bool LolaSocket::connect() noexcept {
  if (fd_ >= 0) return true;
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  if (path_.empty() || path_.size() >= sizeof addr.sun_path) {
    errno_ = ENAMETOOLONG;
    return false;
  }
  std::memcpy(addr.sun_path, path_.c_str(), path_.size() + 1);
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    errno_ = errno;
    return false;
  }
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    errno_ = errno;
    ::close(fd);
    return false;
  }
  fd_ = fd;
  errno_ = 0;
  rx_len_ = 0;
  pending_len_ = 0;
  have_packet_ = false;
  return true;
}

void LolaSocket::disconnect() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  rx_len_ = 0;
  pending_len_ = 0;
}

bool LolaSocket::drain() noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: LoLA's socket");
  for (;;) {
    if (rx_len_ == rx_.size()) {
      // Eight packets queued: keep the newest whole ones' tail (everything but the oldest).
      std::memmove(rx_.data(), rx_.data() + kLolaSensorPacketSize, rx_len_ - kLolaSensorPacketSize);
      rx_len_ -= kLolaSensorPacketSize;
      ++stale_;
    }
    const ssize_t n = ::recv(fd_, rx_.data() + rx_len_, rx_.size() - rx_len_, MSG_DONTWAIT);
    if (n > 0) {
      rx_len_ += static_cast<std::size_t>(n);
      continue;
    }
    if (n == 0) {
      errno_ = ECONNRESET;
      disconnect();
      return false;
    }
    if (errno == EINTR) continue;
    if (errno == EAGAIN || errno == EWOULDBLOCK) break;
    errno_ = errno;
    disconnect();
    return false;
  }
  // Whole packets: the newest one is the packet, older ones are stale.
  const std::size_t whole = rx_len_ / kLolaSensorPacketSize;
  if (whole > 0) {
    const std::size_t newest = (whole - 1) * kLolaSensorPacketSize;
    std::memcpy(packet_.data(), rx_.data() + newest, kLolaSensorPacketSize);
    stale_ += whole - 1;
    packets_ += whole;
    const std::size_t used = whole * kLolaSensorPacketSize;
    std::memmove(rx_.data(), rx_.data() + used, rx_len_ - used);
    rx_len_ -= used;
    have_packet_ = true;
  }
  return true;
}

LolaSocket::Wait LolaSocket::wait_packet(Clock& clock, std::int64_t deadline_ns) noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: LoLA's socket");
  have_packet_ = false;
  for (;;) {
    if (fd_ < 0) return Wait::disconnected;
    if (!drain()) return Wait::disconnected;
    if (have_packet_) return Wait::packet;
    const std::int64_t left = deadline_ns - clock.now_ns();
    if (left <= 0) return Wait::timeout;
    pollfd p{fd_, POLLIN, 0};
    const timespec ts{static_cast<time_t>(left / 1'000'000'000),
                      static_cast<long>(left % 1'000'000'000)};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) {
      errno_ = errno;
      disconnect();
      return Wait::disconnected;
    }
    // Readable, hung up or timed out: drain() at the top tells which.
  }
}

bool LolaSocket::flush_pending() noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: LoLA's socket");
  while (pending_len_ > 0) {
    const ssize_t n = ::send(fd_, pending_.data(), pending_len_, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (n > 0) {
      std::memmove(pending_.data(), pending_.data() + n,
                   pending_len_ - static_cast<std::size_t>(n));
      pending_len_ -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) return false;
    errno_ = n < 0 ? errno : ECONNRESET;
    disconnect();
    return false;
  }
  return true;
}

bool LolaSocket::send(const std::uint8_t* data, std::size_t n) noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: LoLA's socket");
  if (fd_ < 0) return false;
  if (!flush_pending()) {
    if (fd_ >= 0) ++send_blocked_;  // still full: this reply is dropped, not queued
    return false;
  }
  std::size_t off = 0;
  while (off < n) {
    const ssize_t k = ::send(fd_, data + off, n - off, MSG_DONTWAIT | MSG_NOSIGNAL);
    if (k > 0) {
      off += static_cast<std::size_t>(k);
      continue;
    }
    if (k < 0 && errno == EINTR) continue;
    if (k < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      // Keep the rest of this map: the peer reads a stream, so it must arrive whole.
      const std::size_t rest = n - off;
      if (rest <= pending_.size()) {
        std::memcpy(pending_.data(), data + off, rest);
        pending_len_ = rest;
      }
      ++send_blocked_;
      return true;
    }
    errno_ = k < 0 ? errno : ECONNRESET;
    disconnect();
    return false;
  }
  return true;
}

}  // namespace sketchbot::hal::nao
