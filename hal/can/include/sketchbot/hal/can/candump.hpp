// can-utils candump log lines, read and written: `(SEC.FRAC) IFACE FRAME[ T|R]`.
//
// Grammar (can-utils lib.c and candump.c; python-can's canutils.py writes the same with SEC
// unpadded and always a direction suffix):
//   SEC     decimal digits (candump pads to 10)      FRAC  1 to 9 digits (candump: 6)
//   IFACE   1..15 characters, no white space
//   FRAME   ID#DATA      ID = 3 hex digits (standard) or 8 (extended, or an error frame when
//                        0x20000000 is set); DATA = 0..8 bytes as hex pairs, '.' allowed
//                        between bytes, upper or lower case; an optional _D (D = 9..F) gives
//                        a raw DLC above 8 for an 8-byte frame
//           ID#R[L]      remote frame, optional length digit 0..8
//           ID##F...     CAN FD: recognised and refused (our transports are classic CAN)
//   suffix  ' T' or ' R' (candump -x, python-can): sent by / received by the logger
// Parsing and formatting are pure and allocation-free; the caller owns the buffers.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sketchbot/hal/can/frame.hpp"

namespace sketchbot::hal::can {

struct CandumpEntry {
  std::int64_t time_ns = 0;  ///< SEC.FRAC as nanoseconds
  char iface[16] = {};       ///< NUL-terminated
  Frame frame{};
  std::uint8_t raw_dlc = 0;  ///< 9..15 when the line gave _D, else 0
  char direction = 0;        ///< 'T', 'R' or 0 (no suffix)
};

enum class CandumpError : std::uint8_t {
  ok,
  no_timestamp,  ///< expected '(' SEC '.' FRAC ')'
  bad_timestamp,
  timestamp_range,  ///< seconds too large for a 64-bit count of nanoseconds
  no_interface,
  interface_too_long,
  bad_interface,  ///< a control, NUL or non-ASCII byte in the interface name
  no_frame,
  bad_id,       ///< not 3 or 8 hex digits before '#'
  bad_data,     ///< odd digit count, a non-hex character or more than 8 bytes
  bad_rtr,      ///< 'R' followed by something other than one digit 0..8
  bad_raw_dlc,  ///< _D needs 8 data bytes and D in 9..F
  can_fd,       ///< ID##... CAN FD frame
  bad_suffix,   ///< something after the frame other than ' T' / ' R'
};
const char* to_string(CandumpError e) noexcept;

struct CandumpParse {
  CandumpError error = CandumpError::ok;
  std::size_t column = 0;  ///< 1-based column of the problem
  [[nodiscard]] bool ok() const noexcept { return error == CandumpError::ok; }
};

/// Parses one line (without or with a trailing '\n' / "\r\n").
CandumpParse parse_candump_line(std::string_view line, CandumpEntry& out) noexcept;

/// Writes `(0000000123.456789) iface 123#DEADBEEF` (candump's own layout: SEC padded to 10,
/// FRAC 6 digits, uppercase) plus " T"/" R" when direction is set. No newline. Returns the
/// length, or 0 if `size` is too small (96 bytes always suffice).
std::size_t format_candump_line(const CandumpEntry& e, char* buf, std::size_t size) noexcept;

}  // namespace sketchbot::hal::can
