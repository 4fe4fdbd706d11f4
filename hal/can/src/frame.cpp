#include "sketchbot/hal/can/frame.hpp"

#include <algorithm>
#include <cstring>

namespace sketchbot::hal::can {

Frame make_frame(std::uint32_t id, std::initializer_list<std::uint8_t> data) noexcept {
  Frame f{};
  f.can_id = id & CAN_SFF_MASK;
  const std::size_t n = std::min<std::size_t>(data.size(), CAN_MAX_DLEN);
  std::copy_n(data.begin(), n, f.data);
  f.len = static_cast<std::uint8_t>(n);
  return f;
}

ErrorFrameInfo decode_error_frame(const Frame& f) noexcept {
  ErrorFrameInfo e;
  if (!is_error(f)) return e;
  const std::uint32_t cls = f.can_id & CAN_ERR_MASK;
  e.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
  e.restarted = (cls & CAN_ERR_RESTARTED) != 0;
  e.no_ack = (cls & CAN_ERR_ACK) != 0;
  e.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
  e.lost_arbitration = (cls & CAN_ERR_LOSTARB) != 0;
  e.protocol = (cls & CAN_ERR_PROT) != 0;
  e.transceiver = (cls & CAN_ERR_TRX) != 0;
  e.bus_error = (cls & CAN_ERR_BUSERROR) != 0;
  if ((cls & CAN_ERR_CRTL) != 0 && f.len > 1) {
    const std::uint8_t c = f.data[1];
    e.error_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    e.error_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    e.overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0;
    e.back_to_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
  }
  if ((cls & CAN_ERR_CNT) != 0 && f.len > 7) {
    e.tx_errors = f.data[6];
    e.rx_errors = f.data[7];
  }
  return e;
}

std::string to_text(const Frame& f) {
  static constexpr char kHex[] = "0123456789ABCDEF";
  std::string s;
  const bool eight = is_extended(f) || is_error(f);
  const std::uint32_t id = eight ? (f.can_id & (CAN_EFF_MASK | CAN_ERR_FLAG)) : frame_id(f);
  for (int shift = eight ? 28 : 8; shift >= 0; shift -= 4) s += kHex[(id >> shift) & 0xF];
  s += '#';
  if (is_remote(f)) {
    s += 'R';
    if (f.len > 0) s += static_cast<char>('0' + std::min<int>(f.len, 8));
    return s;
  }
  for (int i = 0; i < std::min<int>(f.len, CAN_MAX_DLEN); ++i) {
    s += kHex[f.data[i] >> 4];
    s += kHex[f.data[i] & 0xF];
  }
  return s;
}

}  // namespace sketchbot::hal::can
