#include "sketchbot/hal/can/bus_load.hpp"

namespace sketchbot::hal::can {
namespace {

// Feeds a frame's bits one by one: the CRC-15 over everything before the CRC field, and the
// transmitter's stuffing (after five equal bits, their complement, which starts the next run).
struct Wire {
  std::uint32_t crc = 0;
  int bits = 0;
  int stuffed = 0;
  int run = 0;
  std::uint32_t last = 2;

  void stuff(std::uint32_t bit) noexcept {
    ++bits;
    if (bit == last) {
      ++run;
    } else {
      last = bit;
      run = 1;
    }
    if (run == 5) {
      ++stuffed;
      last ^= 1u;
      run = 1;
    }
  }
  void field(std::uint32_t value, int count) noexcept {
    for (int i = count - 1; i >= 0; --i) {
      const std::uint32_t bit = (value >> i) & 1u;
      const std::uint32_t next = bit ^ ((crc >> 14) & 1u);
      crc = (crc << 1) & 0x7FFF;
      if (next != 0) crc ^= 0x4599;
      stuff(bit);
    }
  }
};

}  // namespace

int frame_bits(const Frame& f) noexcept {
  const bool rtr = is_remote(f);
  const int len = f.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.len;
  Wire w;
  w.field(0, 1);  // SOF
  if (is_extended(f)) {
    const std::uint32_t id = f.can_id & CAN_EFF_MASK;
    w.field(id >> 18, 11);
    w.field(3, 2);  // SRR, IDE
    w.field(id & 0x3FFFF, 18);
    w.field(rtr ? 1 : 0, 1);
    w.field(0, 2);  // r1, r0
  } else {
    w.field(f.can_id & CAN_SFF_MASK, 11);
    w.field(rtr ? 1 : 0, 1);
    w.field(0, 2);  // IDE, r0
  }
  w.field(static_cast<std::uint32_t>(len), 4);
  if (!rtr) {
    for (int i = 0; i < len; ++i) w.field(f.data[i], 8);
  }
  const std::uint32_t crc = w.crc;
  for (int i = 14; i >= 0; --i) w.stuff((crc >> i) & 1u);
  return w.bits + w.stuffed + 13;  // + CRC delimiter, ACK slot and delimiter, EOF, IFS
}

}  // namespace sketchbot::hal::can
