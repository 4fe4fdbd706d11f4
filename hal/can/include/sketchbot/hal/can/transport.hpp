// A CAN transport: where frames go out and come in. Two implementations with the same
// frames and the same behaviour as far as a backend can tell: SocketCanTransport (a kernel
// raw socket on can0 / vcan0) and an InProcessBus endpoint (hosts without kernel CAN, and
// the lock-step simulation). Nothing above this interface knows which one it has.
//
// send() and receive() are real-time safe: no allocation, no exceptions, no locks; send never
// blocks, receive blocks at most `timeout_ns` (the backend's own I/O wait).
#pragma once

#include <cstdint>
#include <string_view>

#include "sketchbot/hal/can/frame.hpp"

namespace sketchbot::hal::can {

/// A receive filter: a frame matches when (frame.can_id & mask) == (id & mask), as
/// CAN_RAW_FILTER. Filters are OR'ed.
struct Filter {
  std::uint32_t id = 0;
  std::uint32_t mask = 0;
};
/// The filter that passes exactly one standard data-frame id.
inline Filter exact_standard_id(std::uint32_t id) noexcept {
  return {id & CAN_SFF_MASK, CAN_SFF_MASK | CAN_EFF_FLAG | CAN_RTR_FLAG};
}

enum class TxStatus : std::uint8_t {
  ok,
  would_block,  ///< ENOBUFS / EAGAIN: queue full; the frame is dropped, count it as missed
  down,         ///< ENETDOWN: the interface is down
  error,        ///< anything else; errno-level detail is in the stats
};
enum class RxStatus : std::uint8_t { frame, timeout, error };

struct RxFrame {
  Frame frame{};
  /// Receive time on the loop's clock: SocketCAN's kernel software stamp (CLOCK_REALTIME)
  /// moved onto CLOCK_MONOTONIC; in process, the bus clock.
  std::int64_t stamp_ns = 0;
};

struct TransportStats {
  std::uint64_t tx_frames = 0;
  std::uint64_t tx_would_block = 0;
  std::uint64_t tx_errors = 0;
  std::uint64_t rx_frames = 0;
  std::uint64_t rx_errors = 0;
  std::uint64_t rx_bad_size = 0;   ///< reads of a size other than a classic frame
  std::uint64_t error_frames = 0;  ///< error frames received (they are delivered too)
  std::uint64_t kernel_drops = 0;  ///< frames the receive queue dropped (SO_RXQ_OVFL)
  int last_errno = 0;
};

class Transport {
 public:
  virtual ~Transport() = default;
  /// Interface name (`vcan0`) or the in-process bus's name.
  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  virtual TxStatus send(const Frame& f) noexcept = 0;
  /// Waits up to timeout_ns (0: just looks) for one frame that passed the filters; error
  /// frames come through too when the transport was opened to receive them.
  virtual RxStatus receive(RxFrame& out, std::int64_t timeout_ns) noexcept = 0;
  [[nodiscard]] virtual const TransportStats& stats() const noexcept = 0;
};

}  // namespace sketchbot::hal::can
