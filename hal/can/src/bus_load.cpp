#include "sketchbot/hal/can/bus_load.hpp"

namespace sketchbot::hal::can {
namespace {

// The bits of one frame before stuffing, most significant first, at most 1+32+6+64+15.
struct BitStream {
  std::uint8_t bit[128];
  int n = 0;
  void push(std::uint32_t value, int count) noexcept {
    for (int i = count - 1; i >= 0; --i) bit[n++] = static_cast<std::uint8_t>((value >> i) & 1u);
  }
};

std::uint32_t crc15(const BitStream& s) noexcept {
  std::uint32_t crc = 0;
  for (int i = 0; i < s.n; ++i) {
    const std::uint32_t next = s.bit[i] ^ ((crc >> 14) & 1u);
    crc = (crc << 1) & 0x7FFF;
    if (next != 0) crc ^= 0x4599;
  }
  return crc;
}

}  // namespace

int frame_bits(const Frame& f) noexcept {
  const bool rtr = is_remote(f);
  const int len = f.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.len;
  BitStream s;
  s.push(0, 1);  // SOF
  if (is_extended(f)) {
    const std::uint32_t id = f.can_id & CAN_EFF_MASK;
    s.push(id >> 18, 11);
    s.push(1, 1);  // SRR
    s.push(1, 1);  // IDE
    s.push(id & 0x3FFFF, 18);
    s.push(rtr ? 1 : 0, 1);
    s.push(0, 2);  // r1, r0
  } else {
    s.push(f.can_id & CAN_SFF_MASK, 11);
    s.push(rtr ? 1 : 0, 1);
    s.push(0, 2);  // IDE, r0
  }
  s.push(static_cast<std::uint32_t>(len), 4);
  if (!rtr) {
    for (int i = 0; i < len; ++i) s.push(f.data[i], 8);
  }
  s.push(crc15(s), 15);
  // Stuffing: after five equal bits the transmitter inserts their complement, which then
  // starts the next run.
  int stuffed = 0;
  int run = 0;
  std::uint8_t last = 2;
  for (int i = 0; i < s.n; ++i) {
    if (s.bit[i] == last) {
      ++run;
    } else {
      last = s.bit[i];
      run = 1;
    }
    if (run == 5) {
      ++stuffed;
      last = static_cast<std::uint8_t>(1 - last);
      run = 1;
    }
  }
  return s.n + stuffed + 13;
}

}  // namespace sketchbot::hal::can
