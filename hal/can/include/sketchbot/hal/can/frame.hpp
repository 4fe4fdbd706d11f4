// Classic CAN frames: the kernel's own `struct can_frame` (linux/can.h), used unchanged by
// every transport, so the in-process bus and SocketCAN carry byte-identical frames.
#pragma once

#include <linux/can.h>
#include <linux/can/error.h>

#include <cstdint>
#include <initializer_list>
#include <string>

namespace sketchbot::hal::can {

using Frame = ::can_frame;

/// A standard-id (11-bit) data frame. More than 8 bytes are cut at 8.
Frame make_frame(std::uint32_t id, std::initializer_list<std::uint8_t> data) noexcept;

[[nodiscard]] inline bool is_error(const Frame& f) noexcept {
  return (f.can_id & CAN_ERR_FLAG) != 0;
}
[[nodiscard]] inline bool is_extended(const Frame& f) noexcept {
  return (f.can_id & CAN_EFF_FLAG) != 0;
}
[[nodiscard]] inline bool is_remote(const Frame& f) noexcept {
  return (f.can_id & CAN_RTR_FLAG) != 0;
}
/// The identifier without flag bits (29 bits for extended frames, 11 for standard).
[[nodiscard]] inline std::uint32_t frame_id(const Frame& f) noexcept {
  return is_extended(f) ? (f.can_id & CAN_EFF_MASK) : (f.can_id & CAN_SFF_MASK);
}

/// What an error frame says (linux/can/error.h). Several bits may be set in one frame.
struct ErrorFrameInfo {
  bool bus_off = false;         ///< CAN_ERR_BUSOFF: the controller left the bus
  bool restarted = false;       ///< CAN_ERR_RESTARTED: back on the bus after bus-off
  bool error_passive = false;   ///< CAN_ERR_CRTL with RX/TX passive
  bool error_warning = false;   ///< CAN_ERR_CRTL with RX/TX warning
  bool back_to_active = false;  ///< CAN_ERR_CRTL_ACTIVE
  bool overflow = false;        ///< controller RX/TX buffer overflow
  bool no_ack = false;          ///< CAN_ERR_ACK: nobody acknowledged
  bool tx_timeout = false;
  bool lost_arbitration = false;
  bool protocol = false;       ///< CAN_ERR_PROT
  bool transceiver = false;    ///< CAN_ERR_TRX
  bool bus_error = false;      ///< CAN_ERR_BUSERROR
  std::uint8_t tx_errors = 0;  ///< error counters when CAN_ERR_CNT is set
  std::uint8_t rx_errors = 0;
};
/// Decodes an error frame; the result is all-false for a frame that is not one.
[[nodiscard]] ErrorFrameInfo decode_error_frame(const Frame& f) noexcept;

/// `123#DEADBEEF`-style text (candump's frame syntax), for messages and tests.
std::string to_text(const Frame& f);

}  // namespace sketchbot::hal::can
