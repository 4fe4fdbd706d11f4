// sketchd's --stats in a test: read as the programs read them (rt::RunStats), so a stats file
// that does not parse fails the check, naming its line and column.
#pragma once

#include <CppUTest/TestHarness.h>

#include <cmath>
#include <string>
#include <string_view>

#include "sketchbot/rt/run_stats.hpp"

namespace sketchbot::test {

inline rt::RunStats sketchd_stats(const std::string& path) {
  auto s = rt::RunStats::load(path);
  CHECK_TEXT(s.ok(), s ? "" : s.error().c_str());
  return s ? std::move(*s) : rt::RunStats{};
}

/// A backend counter of the stats; NaN when the backend does not count it.
inline double counter(const rt::RunStats& s, std::string_view key) {
  const auto v = s.backend.counter(key);
  return v ? *v : std::nan("");
}

}  // namespace sketchbot::test
