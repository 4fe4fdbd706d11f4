#include "sketchbot/hal/can/candump.hpp"

#include <cstring>

namespace sketchbot::hal::can {
namespace {

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  return -1;
}

bool is_space(char c) noexcept {
  return c == ' ' || c == '\t';
}

CandumpParse fail(CandumpError e, std::size_t index) noexcept {
  return {e, index + 1};
}

}  // namespace

const char* to_string(CandumpError e) noexcept {
  switch (e) {
    case CandumpError::ok:
      return "ok";
    case CandumpError::no_timestamp:
      return "expected a timestamp '(SEC.FRAC)'";
    case CandumpError::bad_timestamp:
      return "malformed timestamp: expected '(' digits '.' 1 to 9 digits ')'";
    case CandumpError::timestamp_range:
      return "timestamp out of range: over 9223372035 s (nanoseconds would overflow 64 bits)";
    case CandumpError::no_interface:
      return "expected an interface name after the timestamp";
    case CandumpError::bad_interface:
      return "interface name with a control or non-ASCII character";
    case CandumpError::interface_too_long:
      return "interface name longer than 15 characters";
    case CandumpError::no_frame:
      return "expected a frame 'ID#DATA' after the interface";
    case CandumpError::bad_id:
      return "expected 3 (standard) or 8 (extended) hex digits before '#'";
    case CandumpError::bad_data:
      return "malformed data: expected up to 8 bytes as pairs of hex digits";
    case CandumpError::bad_rtr:
      return "malformed remote frame: expected 'R' and at most one length digit 0..8";
    case CandumpError::bad_raw_dlc:
      return "malformed raw DLC: '_D' needs 8 data bytes and D in 9..F";
    case CandumpError::can_fd:
      return "CAN FD frame ('##'): only classic CAN frames are supported";
    case CandumpError::bad_suffix:
      return "unexpected text after the frame (only ' T' or ' R' may follow)";
  }
  return "?";
}

namespace {

// Each part of a line from column i on, i left after it; ok, or the error and its column.

// (SEC.FRAC): seconds and 1 to 9 digits of a fraction, in nanoseconds.
CandumpParse parse_timestamp(std::string_view line, std::size_t& i, CandumpEntry& out) noexcept {
  const std::size_t n = line.size();
  std::int64_t sec = 0;
  std::size_t digits = 0;
  // The largest whole second whose nanoseconds (plus a fraction) fit in an int64.
  constexpr std::int64_t kMaxSec = (INT64_MAX - 999'999'999) / 1'000'000'000;
  while (i < n && line[i] >= '0' && line[i] <= '9') {
    if (digits >= 12) return fail(CandumpError::bad_timestamp, i);
    sec = sec * 10 + (line[i] - '0');
    if (sec > kMaxSec) return fail(CandumpError::timestamp_range, i);
    ++i;
    ++digits;
  }
  if (digits == 0 || i >= n || line[i] != '.') return fail(CandumpError::bad_timestamp, i);
  ++i;
  std::int64_t frac_ns = 0;
  std::size_t frac_digits = 0;
  while (i < n && line[i] >= '0' && line[i] <= '9') {
    if (frac_digits >= 9) return fail(CandumpError::bad_timestamp, i);
    frac_ns = frac_ns * 10 + (line[i] - '0');
    ++i;
    ++frac_digits;
  }
  if (frac_digits == 0 || i >= n || line[i] != ')') return fail(CandumpError::bad_timestamp, i);
  ++i;
  for (std::size_t k = frac_digits; k < 9; ++k) frac_ns *= 10;
  out.time_ns = sec * 1'000'000'000 + frac_ns;
  return {};
}

// The interface name: 1 to 15 printable ASCII characters after a space.
CandumpParse parse_interface(std::string_view line, std::size_t& i, CandumpEntry& out) noexcept {
  const std::size_t n = line.size();
  const std::size_t before_space = i;
  while (i < n && is_space(line[i])) ++i;
  if (i == before_space || i >= n) return fail(CandumpError::no_interface, i);
  const std::size_t iface_start = i;
  while (i < n && !is_space(line[i])) ++i;
  if (i - iface_start > 15) return fail(CandumpError::interface_too_long, iface_start);
  for (std::size_t k = iface_start; k < i; ++k) {
    const auto c = static_cast<unsigned char>(line[k]);
    if (c < 0x21 || c > 0x7E) return fail(CandumpError::bad_interface, k);
  }
  std::memcpy(out.iface, line.data() + iface_start, i - iface_start);
  out.iface[i - iface_start] = '\0';
  while (i < n && is_space(line[i])) ++i;
  if (i >= n) return fail(CandumpError::no_frame, i);
  return {};
}

// The identifier: 3 hex digits (standard), or 8 (extended, or an error frame), then '#'.
CandumpParse parse_id(std::string_view line, std::size_t& i, CandumpEntry& out) noexcept {
  const std::size_t n = line.size();
  const std::size_t id_start = i;
  std::uint32_t id = 0;
  while (i < n && hex_value(line[i]) >= 0) {
    id = (id << 4) | static_cast<std::uint32_t>(hex_value(line[i]));
    ++i;
    if (i - id_start > 8) return fail(CandumpError::bad_id, id_start);
  }
  const std::size_t id_len = i - id_start;
  if (i >= n || line[i] != '#') {
    return fail(id_len == 0 ? CandumpError::no_frame : CandumpError::bad_id, i);
  }
  if (id_len == 3) {
    if (id > CAN_SFF_MASK) return fail(CandumpError::bad_id, id_start);
    out.frame.can_id = id;
  } else if (id_len == 8) {
    if ((id & CAN_ERR_FLAG) != 0) {
      out.frame.can_id = id & (CAN_ERR_MASK | CAN_ERR_FLAG);
    } else {
      if (id > CAN_EFF_MASK) return fail(CandumpError::bad_id, id_start);
      out.frame.can_id = id | CAN_EFF_FLAG;
    }
  } else {
    return fail(CandumpError::bad_id, id_start);
  }
  return {};
}

// After '#': a remote frame (R and an optional length) or up to 8 data bytes and a raw DLC.
CandumpParse parse_payload(std::string_view line, std::size_t& i, CandumpEntry& out) noexcept {
  const std::size_t n = line.size();
  ++i;  // '#'
  if (i < n && line[i] == '#') return fail(CandumpError::can_fd, i);
  if (i < n && (line[i] == 'R' || line[i] == 'r')) {
    out.frame.can_id |= CAN_RTR_FLAG;
    ++i;
    if (i < n && !is_space(line[i])) {
      if (line[i] < '0' || line[i] > '8') return fail(CandumpError::bad_rtr, i);
      out.frame.len = static_cast<std::uint8_t>(line[i] - '0');
      ++i;
    }
    if (i < n && !is_space(line[i])) return fail(CandumpError::bad_rtr, i);
  } else {
    std::size_t bytes = 0;
    while (i < n && !is_space(line[i]) && line[i] != '_') {
      if (line[i] == '.') {
        ++i;
        continue;
      }
      const int hi = hex_value(line[i]);
      const int lo = i + 1 < n ? hex_value(line[i + 1]) : -1;
      if (hi < 0 || lo < 0 || bytes >= CAN_MAX_DLEN) return fail(CandumpError::bad_data, i);
      out.frame.data[bytes++] = static_cast<std::uint8_t>((hi << 4) | lo);
      i += 2;
    }
    out.frame.len = static_cast<std::uint8_t>(bytes);
    if (i < n && line[i] == '_') {
      const int d = i + 1 < n ? hex_value(line[i + 1]) : -1;
      if (bytes != 8 || d < 9 || (i + 2 < n && !is_space(line[i + 2]))) {
        return fail(CandumpError::bad_raw_dlc, i);
      }
      out.raw_dlc = static_cast<std::uint8_t>(d);
      i += 2;
    }
  }
  return {};
}

}  // namespace

CandumpParse parse_candump_line(std::string_view line, CandumpEntry& out) noexcept {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  out = CandumpEntry{};
  std::size_t i = 0;
  const std::size_t n = line.size();
  while (i < n && is_space(line[i])) ++i;
  if (i >= n || line[i] != '(') return fail(CandumpError::no_timestamp, i);
  ++i;
  for (auto part : {parse_timestamp, parse_interface, parse_id, parse_payload})
    if (const CandumpParse r = part(line, i, out); !r.ok()) return r;
  // Optional direction suffix, then only trailing space.
  while (i < n && is_space(line[i])) ++i;
  if (i < n && (line[i] == 'T' || line[i] == 'R')) {
    out.direction = line[i];
    ++i;
    while (i < n && is_space(line[i])) ++i;
  }
  if (i < n) return fail(CandumpError::bad_suffix, i);
  return {};
}

std::size_t format_candump_line(const CandumpEntry& e, char* buf, std::size_t size) noexcept {
  char tmp[112];
  std::size_t k = 0;
  auto put = [&](char c) { tmp[k++] = c; };
  auto put_digits = [&](std::int64_t v, int width) {
    char d[20];
    int m = 0;
    do {
      d[m++] = static_cast<char>('0' + v % 10);
      v /= 10;
    } while (v > 0 && m < 20);
    for (int pad = m; pad < width; ++pad) put('0');
    while (m > 0) put(d[--m]);
  };
  const std::int64_t t = e.time_ns < 0 ? 0 : e.time_ns;
  put('(');
  put_digits(t / 1'000'000'000, 10);
  put('.');
  put_digits((t % 1'000'000'000) / 1000, 6);
  put(')');
  put(' ');
  for (std::size_t c = 0; c < 15 && e.iface[c] != '\0'; ++c) put(e.iface[c]);
  put(' ');
  static constexpr char kHex[] = "0123456789ABCDEF";
  const Frame& f = e.frame;
  const bool eight = is_extended(f) || is_error(f);
  const std::uint32_t id = eight ? (f.can_id & (CAN_EFF_MASK | CAN_ERR_FLAG)) : frame_id(f);
  for (int shift = eight ? 28 : 8; shift >= 0; shift -= 4) put(kHex[(id >> shift) & 0xF]);
  put('#');
  if (is_remote(f)) {
    put('R');
    if (f.len > 0) put(static_cast<char>('0' + (f.len > 8 ? 8 : f.len)));
  } else {
    const int len = f.len > CAN_MAX_DLEN ? CAN_MAX_DLEN : f.len;
    for (int b = 0; b < len; ++b) {
      put(kHex[f.data[b] >> 4]);
      put(kHex[f.data[b] & 0xF]);
    }
    if (len == 8 && e.raw_dlc >= 9 && e.raw_dlc <= 15) {
      put('_');
      put(kHex[e.raw_dlc]);
    }
  }
  if (e.direction == 'T' || e.direction == 'R') {
    put(' ');
    put(e.direction);
  }
  if (k + 1 > size) return 0;
  std::memcpy(buf, tmp, k);
  buf[k] = '\0';
  return k;
}

}  // namespace sketchbot::hal::can
