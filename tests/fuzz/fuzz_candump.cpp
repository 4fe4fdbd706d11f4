// libFuzzer target: candump log lines. A line that parses must format back to a line that
// parses to the same frame (at candump's microsecond resolution: the writer keeps 6 digits).
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string_view>

#include "sketchbot/hal/can/candump.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sketchbot::hal::can;
  CandumpEntry e;
  const CandumpParse p =
      parse_candump_line(std::string_view(reinterpret_cast<const char*>(data), size), e);
  if (!p.ok()) {
    if (p.column > size + 1) __builtin_trap();
    return 0;
  }
  char buf[128];
  const std::size_t n = format_candump_line(e, buf, sizeof buf);
  if (n == 0) __builtin_trap();
  CandumpEntry back;
  if (!parse_candump_line(std::string_view(buf, n), back).ok()) __builtin_trap();
  if (back.time_ns != e.time_ns / 1000 * 1000 || back.frame.can_id != e.frame.can_id ||
      back.frame.len != e.frame.len || std::memcmp(back.frame.data, e.frame.data, e.frame.len) != 0)
    __builtin_trap();
  return 0;
}
