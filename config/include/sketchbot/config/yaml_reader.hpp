// Typed, validating reads from a YAML document (yaml_document.hpp).
//
// Start-up code only. Every reader reports into one Diagnostics and returns std::nullopt on
// error, so one pass over a file collects all its mistakes. Messages name the dotted path of the
// value (`loop.period_s`) and what was expected; the Diagnostics adds file:line:column.
//
//   - numbers: plain scalars only, decimal or exponent form; .inf/.nan and overflow are errors
//   - integers: decimal or 0x hex, within int64
//   - booleans: true/false (any case)
//   - strings: any scalar
//   - mappings: each key read once; keys never asked for are "unknown key" errors at finish()
#pragma once

#include <array>
#include <cstdint>
#include <initializer_list>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/config/yaml_document.hpp"

namespace sketchbot::config {

/// One word of an enumeration as the config spells it.
template <class E>
struct Choice {
  std::string_view name;
  E value;
};

/// The config's word for `value` in `table` ("?" if it has none).
template <class E>
std::string_view name_of(std::span<const Choice<E>> table, E value) {
  for (const auto& c : table) {
    if (c.value == value) return c.name;
  }
  return "?";
}

enum class Need { optional, required };

class Reader {
 public:
  explicit Reader(Diagnostics& diag) : diag_(diag) {}

  [[nodiscard]] Diagnostics& diag() { return diag_; }
  void error(const Node& at, std::string_view path, std::string_view message);

  std::optional<double> number(const Node& n, std::string_view path);
  /// A number in [lo, hi] (closed range; hi >= 1e300 means no upper bound).
  std::optional<double> number_in(const Node& n, std::string_view path, double lo, double hi);
  /// A number > lo (open below), <= hi.
  std::optional<double> number_above(const Node& n, std::string_view path, double lo,
                                     double hi = 1e300);
  std::optional<std::int64_t> integer(const Node& n, std::string_view path);
  std::optional<std::int64_t> integer_in(const Node& n, std::string_view path, std::int64_t lo,
                                         std::int64_t hi);
  std::optional<bool> boolean(const Node& n, std::string_view path);
  std::optional<std::string> string(const Node& n, std::string_view path);
  /// A list of exactly N numbers.
  template <std::size_t N>
  std::optional<std::array<double, N>> numbers(const Node& n, std::string_view path) {
    std::array<double, N> out{};
    if (!fixed_list(n, path, N)) return std::nullopt;
    bool ok = true;
    for (std::size_t i = 0; i < N; ++i) {
      auto v = number(*n.items[i], item_path(path, i));
      if (v)
        out[i] = *v;
      else
        ok = false;
    }
    if (!ok) return std::nullopt;
    return out;
  }
  /// One of a fixed set of words.
  template <class E>
  std::optional<E> choice(const Node& n, std::string_view path,
                          std::span<const Choice<E>> options) {
    auto s = word(n, path);
    if (!s) return std::nullopt;
    for (const auto& o : options) {
      if (o.name == *s) return o.value;
    }
    std::string names;
    for (const auto& o : options) {
      if (!names.empty()) names += ", ";
      names += o.name;
    }
    error(n, path, "expected one of " + names + "; got " + describe(n));
    return std::nullopt;
  }
  /// The node must be a sequence; reports otherwise.
  bool list(const Node& n, std::string_view path);
  /// The node must be a sequence of exactly `count` items.
  bool fixed_list(const Node& n, std::string_view path, std::size_t count);

  static std::string item_path(std::string_view path, std::size_t index);

 private:
  std::optional<std::string> word(const Node& n, std::string_view path);
  Diagnostics& diag_;
};

/// Reads one mapping. Ask for each key once with optional() or required(); finish() reports
/// the keys nobody asked for, listing the known ones.
class MapReader {
 public:
  /// `where` is the place a missing key is reported at (usually the parent's key).
  MapReader(Reader& reader, const Node& node, std::string path, Mark where);
  /// The root mapping of a document (or an error if the root is something else).
  MapReader(Reader& reader, const Node* root);

  [[nodiscard]] bool valid() const { return node_ != nullptr; }
  [[nodiscard]] const std::string& path() const { return path_; }
  [[nodiscard]] std::string path(std::string_view key) const;

  const Node* optional(std::string_view key);
  const Node* required(std::string_view key);
  /// Mark of a key (not its value), for messages about the entry as a whole.
  [[nodiscard]] Mark key_mark(std::string_view key) const;
  [[nodiscard]] Mark mark() const { return where_; }
  /// Whether the mapping has `key` (without asking for it).
  [[nodiscard]] bool has(std::string_view key) const;
  void finish();

  /// A sub-mapping under `key`; invalid (and reported) if present but not a mapping.
  std::optional<MapReader> optional_map(std::string_view key);
  std::optional<MapReader> required_map(std::string_view key);

  // Typed keys: each reads `key` (reporting it when required and missing), checks it, and
  // assigns `out` only when the value is good; it returns the value's node then, else null.
  /// A number in [lo, hi] (hi >= 1e300: no upper bound).
  const Node* number(std::string_view key, double& out, double lo, double hi,
                     Need need = Need::optional);
  /// A number in (lo, hi].
  const Node* number_above(std::string_view key, double& out, double lo, double hi = 1e300,
                           Need need = Need::optional);
  /// An integer in [lo, hi], into any integer type that holds that range.
  template <class I>
  const Node* integer(std::string_view key, I& out, std::int64_t lo, std::int64_t hi,
                      Need need = Need::optional) {
    const Node* v = get(key, need);
    if (v == nullptr) return nullptr;
    auto x = reader_.integer_in(*v, path(key), lo, hi);
    if (!x) return nullptr;
    out = static_cast<I>(*x);
    return v;
  }
  const Node* boolean(std::string_view key, bool& out, Need need = Need::optional);
  const Node* string(std::string_view key, std::string& out, Need need = Need::optional);
  /// One of the words of `options`.
  template <class E>
  const Node* choice(std::string_view key, E& out, std::span<const Choice<E>> options,
                     Need need = Need::optional) {
    const Node* v = get(key, need);
    if (v == nullptr) return nullptr;
    auto x = reader_.choice<E>(*v, path(key), options);
    if (!x) return nullptr;
    out = *x;
    return v;
  }
  [[nodiscard]] Reader& reader() { return reader_; }

 private:
  const Node* get(std::string_view key, Need need) {
    return need == Need::required ? required(key) : optional(key);
  }
  Reader& reader_;
  const Node* node_ = nullptr;
  std::string path_;
  Mark where_;
  std::vector<std::string_view> known_;
  std::vector<bool> used_;
};

/// A table row for read_numbers(): a bounded number key of struct S. `open_below`: the range
/// is (lo, hi] instead of [lo, hi].
template <class S>
struct NumberField {
  std::string_view key;
  double S::*member;
  double lo;
  double hi;
  bool open_below = false;
  Need need = Need::optional;
};

/// Reads every row of `fields` from `m` into `out`.
template <class S>
void read_numbers(MapReader& m, S& out, std::initializer_list<NumberField<S>> fields) {
  for (const auto& f : fields) {
    if (f.open_below) {
      m.number_above(f.key, out.*f.member, f.lo, f.hi, f.need);
    } else {
      m.number(f.key, out.*f.member, f.lo, f.hi, f.need);
    }
  }
}

}  // namespace sketchbot::config
