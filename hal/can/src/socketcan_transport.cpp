#include "sketchbot/hal/can/socketcan_transport.hpp"

#include "sketchbot/hal/clock.hpp"

#include <linux/can/raw.h>
#include <net/if.h>
#include <net/if_arp.h>
#include <poll.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <ctime>
#include <vector>

#include "sketchbot/core/rt_annotations.hpp"

namespace sketchbot::hal::can {
namespace {

std::string errno_text(int e) {
  return std::string(std::strerror(e));
}

}  // namespace

SocketCanTransport::~SocketCanTransport() {
  close();
}

void SocketCanTransport::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
}

Result<> SocketCanTransport::open(const std::string& iface, std::span<const Filter> filters,
                                  std::uint32_t error_mask) {
  close();
  iface_ = iface;
  const std::string where = "CAN interface '" + iface + "': ";
  if (iface.empty() || iface.size() >= IFNAMSIZ) {
    return fail(where + "not an interface name (1 to 15 characters)");
  }
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) {
    const int e = errno;
    if (e == EAFNOSUPPORT || e == EPROTONOSUPPORT) {
      return fail(where + "this kernel has no SocketCAN (socket(PF_CAN, SOCK_RAW, CAN_RAW): " +
                  errno_text(e) +
                  "). Use the loopback backend on the in-process bus, or run vcan in user-mode "
                  "Linux (docs/hil.md)");
    }
    return fail(where + "socket(PF_CAN): " + errno_text(e));
  }
  auto failed = [&](const std::string& what) -> Result<> {
    const int e = errno;
    ::close(fd);
    return sketchbot::fail(where + what + ": " + errno_text(e));
  };
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, iface.c_str(), iface.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) {
    const int e = errno;
    ::close(fd);
    if (e == ENODEV) {
      return fail(where + "no such interface. For a virtual bus: ip link add dev " + iface +
                  " type vcan && ip link set up " + iface);
    }
    return fail(where + "SIOCGIFINDEX: " + errno_text(e));
  }
  const int ifindex = ifr.ifr_ifindex;
  if (::ioctl(fd, SIOCGIFHWADDR, &ifr) == 0 && ifr.ifr_hwaddr.sa_family != ARPHRD_CAN) {
    ::close(fd);
    return fail(where + "not a CAN interface");
  }
  if (::ioctl(fd, SIOCGIFFLAGS, &ifr) == 0 && (ifr.ifr_flags & IFF_UP) == 0) {
    ::close(fd);
    return fail(where + "the interface is down (ip link set up " + iface + ")");
  }
  std::vector<can_filter> kf;
  for (const Filter& f : filters) kf.push_back({f.id, f.mask});
  if (!kf.empty() && ::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, kf.data(),
                                  static_cast<socklen_t>(kf.size() * sizeof(can_filter))) < 0) {
    return failed("CAN_RAW_FILTER");
  }
  const can_err_mask_t mask = error_mask & CAN_ERR_MASK;
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &mask, sizeof mask) < 0) {
    return failed("CAN_RAW_ERR_FILTER");
  }
  const int on = 1;
  if (::setsockopt(fd, SOL_SOCKET, SO_TIMESTAMP, &on, sizeof on) < 0) return failed("SO_TIMESTAMP");
  if (::setsockopt(fd, SOL_SOCKET, SO_RXQ_OVFL, &on, sizeof on) < 0) return failed("SO_RXQ_OVFL");
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof addr) < 0) return failed("bind");
  fd_ = fd;
  stats_ = TransportStats{};
  return ok();
}

TxStatus SocketCanTransport::send(const Frame& f) noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: the CAN socket");
  if (fd_ < 0) return TxStatus::error;
  for (;;) {
    const ssize_t n = ::send(fd_, &f, sizeof f, MSG_DONTWAIT);
    if (n == static_cast<ssize_t>(sizeof f)) {
      ++stats_.tx_frames;
      return TxStatus::ok;
    }
    const int e = n < 0 ? errno : EIO;
    if (e == EINTR) continue;
    stats_.last_errno = e;
    if (e == ENOBUFS || e == EAGAIN) {
      ++stats_.tx_would_block;
      return TxStatus::would_block;
    }
    ++stats_.tx_errors;
    return e == ENETDOWN ? TxStatus::down : TxStatus::error;
  }
}

RxStatus SocketCanTransport::receive(RxFrame& out, std::int64_t timeout_ns) noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own I/O: the CAN socket");
  if (fd_ < 0) return RxStatus::error;
  const std::int64_t deadline = monotonic_ns() + (timeout_ns > 0 ? timeout_ns : 0);
  for (;;) {
    alignas(cmsghdr) char control[CMSG_SPACE(sizeof(timeval)) + CMSG_SPACE(sizeof(std::uint32_t))];
    iovec iov{&out.frame, sizeof out.frame};
    msghdr msg{};
    msg.msg_iov = &iov;
    msg.msg_iovlen = 1;
    msg.msg_control = control;
    msg.msg_controllen = sizeof control;
    const ssize_t n = ::recvmsg(fd_, &msg, MSG_DONTWAIT);
    if (n >= 0) {
      if (n != static_cast<ssize_t>(CAN_MTU)) {
        ++stats_.rx_bad_size;
        continue;  // not a classic frame (CAN FD is not enabled): drop, look again
      }
      // The kernel stamps on CLOCK_REALTIME; the loop compares on CLOCK_MONOTONIC. Moved
      // across by the offset between the two clocks now (a wall-clock step is not a delay).
      const std::int64_t mono_now = monotonic_ns();
      out.stamp_ns = mono_now;
      for (cmsghdr* c = CMSG_FIRSTHDR(&msg); c != nullptr; c = CMSG_NXTHDR(&msg, c)) {
        if (c->cmsg_level != SOL_SOCKET) continue;
        if (c->cmsg_type == SO_TIMESTAMP) {
          timeval tv{};
          std::memcpy(&tv, CMSG_DATA(c), sizeof tv);
          timespec wall{};
          clock_gettime(CLOCK_REALTIME, &wall);
          const std::int64_t kernel =
              static_cast<std::int64_t>(tv.tv_sec) * 1'000'000'000 + tv.tv_usec * 1000;
          const std::int64_t wall_ns =
              static_cast<std::int64_t>(wall.tv_sec) * 1'000'000'000 + wall.tv_nsec;
          // Never later than now (the stamp was taken before recvmsg returned).
          out.stamp_ns = std::min(mono_now, kernel - (wall_ns - mono_now));
        } else if (c->cmsg_type == SO_RXQ_OVFL) {
          std::uint32_t drops = 0;
          std::memcpy(&drops, CMSG_DATA(c), sizeof drops);
          stats_.kernel_drops = drops;
        }
      }
      ++stats_.rx_frames;
      if (is_error(out.frame)) ++stats_.error_frames;
      return RxStatus::frame;
    }
    const int e = errno;
    if (e == EINTR) continue;
    if (e != EAGAIN && e != EWOULDBLOCK) {
      stats_.last_errno = e;
      ++stats_.rx_errors;
      return RxStatus::error;
    }
    const std::int64_t left = deadline - monotonic_ns();
    if (left <= 0) return RxStatus::timeout;
    pollfd p{fd_, POLLIN, 0};
    const timespec ts{static_cast<time_t>(left / 1'000'000'000),
                      static_cast<long>(left % 1'000'000'000)};
    const int r = ::ppoll(&p, 1, &ts, nullptr);
    if (r < 0 && errno != EINTR) {
      stats_.last_errno = errno;
      ++stats_.rx_errors;
      return RxStatus::error;
    }
    if (r == 0) return RxStatus::timeout;
  }
}

}  // namespace sketchbot::hal::can
