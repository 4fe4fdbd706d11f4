// Set-up texts for the settings tests: a set-up read as the tests read it, edits of the bundled
// loopback set-up, and the one-error-at-this-place check (tests/config, tests/hal/*).
#pragma once

#include <CppUTest/TestHarness.h>

#include <optional>
#include <string>
#include <string_view>

#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"

namespace sketchbot::test {

using config::Diagnostic;
using config::Diagnostics;
using config::Mark;
using config::RobotConfig;

// A whole set-up as the tests read it: config/'s sections, and the backend's settings.
struct Loaded : RobotConfig {
  hal::backends::BackendSettings settings;
};
inline std::optional<Loaded> loaded(std::optional<hal::backends::Setup> s) {
  if (!s) return std::nullopt;
  Loaded l;
  static_cast<RobotConfig&>(l) = std::move(s->robot);
  l.settings = std::move(s->backend);
  return l;
}
inline std::optional<Loaded> parse_robot_config(std::string_view text, Diagnostics& d) {
  return loaded(hal::backends::parse_setup(text, d));
}
inline std::optional<Loaded> load_robot_config(const std::string& path, Diagnostics& d) {
  return loaded(hal::backends::load_setup(path, d));
}

inline std::string base_text() {
  return read_file(source("config/loopback.yaml"));
}
inline std::string nao_v6_text() {
  return read_file(source("config/nao-v6.yaml"));
}
inline std::string cia402_text() {
  return read_file(source("config/cia402-loopback.yaml"));
}

// Replaces the first occurrence of `from` (which must occur) by `to`.
inline std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  if (pos == std::string::npos) FAIL(("test set-up: '" + from + "' not in the text").c_str());
  text.replace(pos, from.size(), to);
  return text;
}

// The shipped config with its calibration block replaced by `block`.
// The text without the (first) line containing `needle`.
inline std::string drop_line(std::string text, const std::string& needle) {
  const auto pos = text.find(needle);
  if (pos == std::string::npos) FAIL(("test set-up: '" + needle + "' not in the text").c_str());
  const auto start = text.rfind('\n', pos) + 1;
  const auto end = text.find('\n', pos);
  text.erase(start, end - start + 1);
  return text;
}

inline std::string with_calibration(const std::string& block) {
  std::string text = base_text();
  const auto from = text.find("\ncalibration:") + 1;
  const auto to = text.find("\nloop:");
  text.replace(from, to - from, block);
  return text;
}

// 1-based line and column of the first occurrence of `needle` (plus `skip` characters).
inline Mark mark_of(const std::string& text, const std::string& needle, int skip = 0) {
  const auto pos = text.find(needle);
  if (pos == std::string::npos) FAIL(("test set-up: '" + needle + "' not in the text").c_str());
  Mark m{1, 1};
  for (std::size_t i = 0; i < pos + static_cast<std::size_t>(skip); ++i) {
    if (text[i] == '\n') {
      ++m.line;
      m.column = 1;
    } else {
      ++m.column;
    }
  }
  return m;
}

// The text must fail with exactly one error, at `at`, whose message contains `part`; the
// formatted form must start with t.yaml:LINE:COL.
inline void expect_error(const std::string& text, Mark at, const std::string& part) {
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  CHECK_FALSE(cfg.has_value());
  if (d.errors().size() != 1) FAIL(("expected one error, got:\n" + d.format_all()).c_str());
  const Diagnostic& e = d.errors().front();
  const std::string formatted = d.format(e);
  if (e.mark.line != at.line || e.mark.column != at.column ||
      formatted.find(part) == std::string::npos) {
    const std::string want = "t.yaml:" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                             ": ...'" + part + "'...";
    FAIL(("want " + want + "\n got " + formatted).c_str());
  }
  const std::string prefix =
      "t.yaml:" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": ";
  CHECK(formatted.rfind(prefix, 0) == 0);
}

}  // namespace sketchbot::test
