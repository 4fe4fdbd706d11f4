// A small JSON writer for the reports the programs write (stats, reports): objects, arrays,
// keys, escaped strings and numbers, with the commas placed by the writer. Nothing is built by
// patching text. Output: `{"a": 1, "b": {"c": "x"}}`, with `newline()` to break long objects
// for people reading the file. Start-up and shutdown code (allocates); header only.
#pragma once

#include <cmath>
#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

namespace sketchbot {

class JsonWriter {
 public:
  JsonWriter& begin_object() { return open('{'); }
  JsonWriter& end_object() { return close('}'); }
  JsonWriter& begin_array() { return open('['); }
  JsonWriter& end_array() { return close(']'); }

  /// The next member's key (inside an object).
  JsonWriter& key(std::string_view k) {
    separate();
    quote(k);
    out_ += ": ";
    after_key_ = true;
    return *this;
  }

  JsonWriter& value(std::string_view s) {
    separate();
    quote(s);
    return *this;
  }
  JsonWriter& value(const char* s) { return value(std::string_view(s)); }
  JsonWriter& value(bool b) { return raw(b ? "true" : "false"); }
  template <class I>
  requires(std::is_integral_v<I> && !std::is_same_v<I, bool>) JsonWriter& value(I v) {
    return raw(std::to_string(v));
  }
  /// A number as printf's %.6g; NaN and infinities (which JSON has not) as null.
  JsonWriter& value(double v) { return number(v, "%.6g"); }
  /// A number with `decimals` digits after the point (%.Nf); NaN and infinities as null.
  JsonWriter& fixed(double v, int decimals) {
    char fmt[16];
    std::snprintf(fmt, sizeof fmt, "%%.%df", decimals);
    return number(v, fmt);
  }
  JsonWriter& null() { return raw("null"); }
  /// An already-written JSON value (another program's output), copied as it is.
  JsonWriter& json(std::string_view text) { return raw(text); }

  /// key(k).value(v) in one.
  template <class T>
  JsonWriter& field(std::string_view k, const T& v) {
    key(k);
    return value(v);
  }
  JsonWriter& field_fixed(std::string_view k, double v, int decimals) {
    key(k);
    return fixed(v, decimals);
  }

  /// A line break before the next member (the file stays one JSON value).
  JsonWriter& newline() {
    break_ = true;
    return *this;
  }

  /// The text so far; a whole value once every object and array is closed.
  [[nodiscard]] const std::string& str() const { return out_; }
  [[nodiscard]] bool complete() const { return first_.empty() && !out_.empty(); }

 private:
  JsonWriter& open(char c) {
    separate();
    out_ += c;
    first_.push_back(true);
    return *this;
  }
  JsonWriter& close(char c) {
    if (!first_.empty()) first_.pop_back();
    out_ += c;
    break_ = false;
    return *this;
  }
  JsonWriter& raw(std::string_view text) {
    separate();
    out_ += text;
    return *this;
  }
  JsonWriter& number(double v, const char* fmt) {
    if (!std::isfinite(v)) return null();
    char b[64];
    std::snprintf(b, sizeof b, fmt, v);
    return raw(b);
  }
  // The comma (and line break) before a member or element; none right after a key.
  void separate() {
    if (after_key_) {
      after_key_ = false;
      return;
    }
    if (first_.empty()) return;
    if (!first_.back()) out_ += break_ ? ",\n " : ", ";
    break_ = false;
    first_.back() = false;
  }
  void quote(std::string_view s) {
    out_ += '"';
    for (const char c : s) {
      const auto u = static_cast<unsigned char>(c);
      if (c == '"' || c == '\\') {
        out_ += '\\';
        out_ += c;
      } else if (u < 0x20) {
        char b[8];
        std::snprintf(b, sizeof b, "\\u%04x", static_cast<unsigned>(u));
        out_ += b;
      } else {
        out_ += c;
      }
    }
    out_ += '"';
  }

  std::string out_;
  std::vector<bool> first_;  // per open container: no member written yet
  bool after_key_ = false;
  bool break_ = false;
};

}  // namespace sketchbot
