#include "sketchbot/config/yaml_reader.hpp"

#include <algorithm>
#include <cctype>
#include <charconv>
#include <cmath>
#include <sstream>

namespace sketchbot::config {
namespace {

std::string lower(std::string_view s) {
  std::string out(s);
  std::transform(out.begin(), out.end(), out.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return out;
}

bool is_non_finite_word(std::string_view s) {
  std::string l = lower(s);
  if (!l.empty() && (l[0] == '+' || l[0] == '-')) l.erase(0, 1);
  return l == ".inf" || l == ".nan" || l == "inf" || l == "nan" || l == "infinity";
}

std::string format_number(double v) {
  std::ostringstream ss;
  ss.precision(12);
  ss << v;
  return ss.str();
}

}  // namespace

void Reader::error(const Node& at, std::string_view path, std::string_view message) {
  std::string m(path);
  if (!m.empty()) m += ": ";
  m += message;
  diag_.error(at.mark, std::move(m));
}

std::optional<double> Reader::number(const Node& n, std::string_view path) {
  if (n.kind != NodeKind::scalar || n.style != ScalarStyle::plain || n.is_null()) {
    error(n, path, "expected a number, got " + describe(n));
    return std::nullopt;
  }
  std::string_view s = n.text;
  if (is_non_finite_word(s)) {
    error(n, path, "expected a finite number, got " + describe(n));
    return std::nullopt;
  }
  if (!s.empty() && s[0] == '+') s.remove_prefix(1);
  double v = 0.0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  if (ec == std::errc::result_out_of_range) {
    error(n, path, "expected a finite number, got " + describe(n) + " (out of double range)");
    return std::nullopt;
  }
  if (ec != std::errc() || end != s.data() + s.size() || !std::isfinite(v)) {
    error(n, path, "expected a number, got " + describe(n));
    return std::nullopt;
  }
  return v;
}

std::optional<double> Reader::number_in(const Node& n, std::string_view path, double lo,
                                        double hi) {
  auto v = number(n, path);
  if (v && (*v < lo || *v > hi)) {
    // Built by appending: GCC 12 at -O3 warns falsely (-Wrestrict, GCC bug 105651) on
    // "literal" + std::string.
    std::string m = format_number(*v);
    if (hi >= 1e300) {
      m.append(" is out of range: must be at least ").append(format_number(lo));
    } else {
      m.append(" is out of range [").append(format_number(lo)).append(", ");
      m.append(format_number(hi)).append("]");
    }
    error(n, path, m);
    return std::nullopt;
  }
  return v;
}

std::optional<double> Reader::number_above(const Node& n, std::string_view path, double lo,
                                           double hi) {
  auto v = number(n, path);
  if (v && (*v <= lo || *v > hi)) {
    std::string range =
        hi >= 1e300 ? "must be greater than " + format_number(lo)
                    : "is out of range (" + format_number(lo) + ", " + format_number(hi) + "]";
    error(n, path, format_number(*v) + (hi >= 1e300 ? " is out of range: " : " ") + range);
    return std::nullopt;
  }
  return v;
}

std::optional<std::int64_t> Reader::integer(const Node& n, std::string_view path) {
  if (n.kind != NodeKind::scalar || n.style != ScalarStyle::plain || n.is_null()) {
    error(n, path, "expected an integer, got " + describe(n));
    return std::nullopt;
  }
  std::string_view s = n.text;
  bool negative = false;
  if (!s.empty() && (s[0] == '+' || s[0] == '-')) {
    negative = s[0] == '-';
    s.remove_prefix(1);
  }
  int base = 10;
  if (s.size() > 2 && s[0] == '0' && (s[1] == 'x' || s[1] == 'X')) {
    base = 16;
    s.remove_prefix(2);
  }
  std::uint64_t u = 0;
  const auto [end, ec] = std::from_chars(s.data(), s.data() + s.size(), u, base);
  const std::uint64_t limit = negative ? 9223372036854775808ULL : 9223372036854775807ULL;
  if (s.empty() || ec != std::errc() || end != s.data() + s.size() || u > limit) {
    error(n, path, "expected an integer, got " + describe(n));
    return std::nullopt;
  }
  return negative ? static_cast<std::int64_t>(0 - u) : static_cast<std::int64_t>(u);
}

std::optional<std::int64_t> Reader::integer_in(const Node& n, std::string_view path,
                                               std::int64_t lo, std::int64_t hi) {
  auto v = integer(n, path);
  if (v && (*v < lo || *v > hi)) {
    error(n, path,
          std::to_string(*v) + " is out of range [" + std::to_string(lo) + ", " +
              std::to_string(hi) + "]");
    return std::nullopt;
  }
  return v;
}

std::optional<bool> Reader::boolean(const Node& n, std::string_view path) {
  if (n.kind == NodeKind::scalar && n.style == ScalarStyle::plain) {
    const std::string l = lower(n.text);
    if (l == "true") return true;
    if (l == "false") return false;
  }
  error(n, path, "expected true or false, got " + describe(n));
  return std::nullopt;
}

std::optional<std::string> Reader::string(const Node& n, std::string_view path) {
  if (n.kind != NodeKind::scalar || n.is_null()) {
    error(n, path, "expected text, got " + describe(n));
    return std::nullopt;
  }
  return n.text;
}

std::optional<std::string> Reader::word(const Node& n, std::string_view path) {
  if (n.kind != NodeKind::scalar || n.is_null()) {
    error(n, path, "expected a word, got " + describe(n));
    return std::nullopt;
  }
  return n.text;
}

bool Reader::list(const Node& n, std::string_view path) {
  if (n.kind != NodeKind::sequence) {
    error(n, path, "expected a list, got " + describe(n));
    return false;
  }
  return true;
}

bool Reader::fixed_list(const Node& n, std::string_view path, std::size_t count) {
  if (n.kind != NodeKind::sequence || n.items.size() != count) {
    std::string got =
        n.kind == NodeKind::sequence ? "a list of " + std::to_string(n.items.size()) : describe(n);
    error(n, path, "expected a list of " + std::to_string(count) + " numbers, got " + got);
    return false;
  }
  return true;
}

std::string Reader::item_path(std::string_view path, std::size_t index) {
  return std::string(path) + "[" + std::to_string(index) + "]";
}

MapReader::MapReader(Reader& reader, const Node& node, std::string path, Mark where)
    : reader_(reader), path_(std::move(path)), where_(where) {
  if (node.kind != NodeKind::mapping) {
    reader_.error(node, path_, "expected a mapping, got " + describe(node));
    return;
  }
  node_ = &node;
  used_.assign(node.entries.size(), false);
}

MapReader::MapReader(Reader& reader, const Node* root) : reader_(reader), where_{1, 1} {
  if (root == nullptr) {
    reader_.diag().error({}, "the file is empty; expected a mapping");
    return;
  }
  if (root->kind != NodeKind::mapping) {
    reader_.error(*root, "", "expected a mapping at the top level, got " + describe(*root));
    return;
  }
  node_ = root;
  where_ = root->mark;
  used_.assign(root->entries.size(), false);
}

std::string MapReader::path(std::string_view key) const {
  return path_.empty() ? std::string(key) : path_ + "." + std::string(key);
}

const Node* MapReader::optional(std::string_view key) {
  known_.push_back(key);
  if (node_ == nullptr) return nullptr;
  for (std::size_t i = 0; i < node_->entries.size(); ++i) {
    if (node_->entries[i].first->text == key) {
      used_[i] = true;
      return node_->entries[i].second;
    }
  }
  return nullptr;
}

const Node* MapReader::required(std::string_view key) {
  const Node* n = optional(key);
  if (n == nullptr && node_ != nullptr) {
    std::string m = path_.empty() ? "" : path_ + ": ";
    reader_.diag().error(where_, m + "missing required key '" + std::string(key) + "'");
  }
  return n;
}

bool MapReader::has(std::string_view key) const {
  if (node_ == nullptr) return false;
  for (const auto& [k, v] : node_->entries) {
    if (k->text == key) return true;
  }
  return false;
}

Mark MapReader::key_mark(std::string_view key) const {
  if (node_ != nullptr) {
    for (const auto& [k, v] : node_->entries) {
      if (k->text == key) return k->mark;
    }
  }
  return where_;
}

void MapReader::finish() {
  if (node_ == nullptr) return;
  for (std::size_t i = 0; i < node_->entries.size(); ++i) {
    if (used_[i]) continue;
    std::string names;
    for (auto k : known_) {
      if (!names.empty()) names += ", ";
      names += k;
    }
    const Node& key = *node_->entries[i].first;
    std::string m = path_.empty() ? "" : path_ + ": ";
    reader_.diag().error(key.mark,
                         m + "unknown key '" + key.text + "' (known keys: " + names + ")");
  }
}

std::optional<MapReader> MapReader::optional_map(std::string_view key) {
  const Node* n = optional(key);
  if (n == nullptr) return std::nullopt;
  MapReader sub(reader_, *n, path(key), key_mark(key));
  if (!sub.valid()) return std::nullopt;
  return sub;
}

std::optional<MapReader> MapReader::required_map(std::string_view key) {
  const Node* n = required(key);
  if (n == nullptr) return std::nullopt;
  MapReader sub(reader_, *n, path(key), key_mark(key));
  if (!sub.valid()) return std::nullopt;
  return sub;
}

const Node* MapReader::number(std::string_view key, double& out, double lo, double hi, Need need) {
  const Node* v = get(key, need);
  if (v == nullptr) return nullptr;
  auto x = reader_.number_in(*v, path(key), lo, hi);
  if (!x) return nullptr;
  out = *x;
  return v;
}

const Node* MapReader::number_above(std::string_view key, double& out, double lo, double hi,
                                    Need need) {
  const Node* v = get(key, need);
  if (v == nullptr) return nullptr;
  auto x = reader_.number_above(*v, path(key), lo, hi);
  if (!x) return nullptr;
  out = *x;
  return v;
}

const Node* MapReader::boolean(std::string_view key, bool& out, Need need) {
  const Node* v = get(key, need);
  if (v == nullptr) return nullptr;
  auto x = reader_.boolean(*v, path(key));
  if (!x) return nullptr;
  out = *x;
  return v;
}

const Node* MapReader::string(std::string_view key, std::string& out, Need need) {
  const Node* v = get(key, need);
  if (v == nullptr) return nullptr;
  auto x = reader_.string(*v, path(key));
  if (!x) return nullptr;
  out = std::move(*x);
  return v;
}

}  // namespace sketchbot::config
