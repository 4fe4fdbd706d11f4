// printf onto the end of a string: the reports' and messages' one formatting helper. Start-up
// and offline code only (it allocates); the hard loop formats nothing.
// Header only, the standard library alone (docs/architecture.md).
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>

namespace sketchbot {

__attribute__((format(printf, 2, 3))) inline void appendf(std::string& out, const char* fmt, ...) {
  va_list ap;
  va_start(ap, fmt);
  va_list again;
  va_copy(again, ap);
  const int n = std::vsnprintf(nullptr, 0, fmt, ap);
  va_end(ap);
  if (n > 0) {
    const std::size_t at = out.size();
    out.resize(at + static_cast<std::size_t>(n) + 1);
    std::vsnprintf(out.data() + at, static_cast<std::size_t>(n) + 1, fmt, again);
    out.resize(at + static_cast<std::size_t>(n));
  }
  va_end(again);
}

}  // namespace sketchbot
