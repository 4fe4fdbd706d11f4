// The one way start-up code reports failure: a value, or a message saying what went wrong.
//
// Everything outside the hard loop that can fail returns Result<T> (Result<> when there is no
// value): backend lifecycle steps, model and path construction, preflight, file writes. The
// message is one line for a person, naming the file, joint or step. Parsers that report many
// errors at once with positions (the set-up, plan and log readers) collect them in
// config::Diagnostics and return an optional instead: nothing, and every message there. The
// hard loop never returns a Result: it returns status enums and counts.
// Header only, the standard library alone, so every layer may use it (docs/architecture.md).
#pragma once

#include <optional>
#include <string>
#include <utility>
#include <variant>

namespace sketchbot {

/// The failure half of a Result: a message.
struct Error {
  std::string message;
};

/// Makes an Error (converts to any Result<T>).
inline Error fail(std::string message) {
  return Error{std::move(message)};
}

template <class T = void>
class [[nodiscard]] Result {
 public:
  Result(T value) : v_(std::in_place_index<0>, std::move(value)) {}  // NOLINT: implicit by design
  Result(Error e) : v_(std::in_place_index<1>, std::move(e)) {}      // NOLINT

  [[nodiscard]] bool ok() const noexcept { return v_.index() == 0; }
  explicit operator bool() const noexcept { return ok(); }

  T& operator*() & { return std::get<0>(v_); }
  const T& operator*() const& { return std::get<0>(v_); }
  T&& operator*() && { return std::get<0>(std::move(v_)); }
  T* operator->() { return &std::get<0>(v_); }
  const T* operator->() const { return &std::get<0>(v_); }
  T& value() & { return std::get<0>(v_); }
  const T& value() const& { return std::get<0>(v_); }
  T&& value() && { return std::get<0>(std::move(v_)); }

  /// The message; empty when ok.
  [[nodiscard]] const std::string& error() const noexcept {
    static const std::string none;
    return ok() ? none : std::get<1>(v_).message;
  }
  /// The value as an optional (moved out), for callers that only need to know whether.
  std::optional<T> take() && {
    if (!ok()) return std::nullopt;
    return std::optional<T>(std::get<0>(std::move(v_)));
  }

 private:
  std::variant<T, Error> v_;
};

template <>
class [[nodiscard]] Result<void> {
 public:
  Result() = default;
  Result(Error e) : error_(std::move(e.message)), ok_(false) {}  // NOLINT: implicit by design

  [[nodiscard]] bool ok() const noexcept { return ok_; }
  explicit operator bool() const noexcept { return ok_; }
  [[nodiscard]] const std::string& error() const noexcept { return error_; }

 private:
  std::string error_;
  bool ok_ = true;
};

/// Success without a value.
inline Result<> ok() {
  return {};
}

/// The same failure with `context` in front ("backend: " + message).
template <class T>
Error with_context(const std::string& context, const Result<T>& r) {
  return Error{context + r.error()};
}

}  // namespace sketchbot
