#include "support/json.hpp"

#include <charconv>
#include <cmath>
#include <string_view>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/config/yaml_document.hpp"

namespace sketchbot::test {
namespace {

using config::Node;
using config::NodeKind;

const Node* child(const Node& n, std::string_view key) {
  if (n.kind == NodeKind::sequence) {
    std::size_t i = 0;
    const auto [p, ec] = std::from_chars(key.data(), key.data() + key.size(), i);
    if (ec != std::errc() || p != key.data() + key.size() || i >= n.items.size()) return nullptr;
    return n.items[i];
  }
  if (n.kind != NodeKind::mapping) return nullptr;
  for (const auto& [k, v] : n.entries)
    if (k->text == key) return v;
  return nullptr;
}

const Node* find_anywhere(const Node& n, std::string_view key) {
  if (n.kind == NodeKind::mapping) {
    for (const auto& [k, v] : n.entries) {
      if (k->text == key) return v;
      if (const Node* f = find_anywhere(*v, key)) return f;
    }
  } else if (n.kind == NodeKind::sequence) {
    for (const Node* item : n.items)
      if (const Node* f = find_anywhere(*item, key)) return f;
  }
  return nullptr;
}

// The node at `key` in the document: a dotted path from the root, or a bare key anywhere.
const Node* node_at(const config::Document& doc, const std::string& key) {
  if (doc.root() == nullptr) return nullptr;
  if (key.find('.') == std::string::npos) return find_anywhere(*doc.root(), key);
  const Node* n = doc.root();
  std::string_view rest = key;
  while (n != nullptr && !rest.empty()) {
    const std::size_t dot = rest.find('.');
    n = child(*n, rest.substr(0, dot));
    rest = dot == std::string_view::npos ? std::string_view{} : rest.substr(dot + 1);
  }
  return n;
}

double number_of(const Node* n) {
  if (n == nullptr || n->kind != NodeKind::scalar || n->style != config::ScalarStyle::plain)
    return std::nan("");
  double v = 0;
  const char* end = n->text.data() + n->text.size();
  const auto [p, ec] = std::from_chars(n->text.data(), end, v);
  return ec == std::errc() && p == end ? v : std::nan("");
}

}  // namespace

double json_number(const std::string& json, const std::string& key) {
  config::Diagnostics diag("(json)");
  const auto doc = config::Document::parse(json, diag);
  return doc ? number_of(node_at(*doc, key)) : std::nan("");
}

std::string json_text(const std::string& json, const std::string& key) {
  config::Diagnostics diag("(json)");
  const auto doc = config::Document::parse(json, diag);
  const Node* n = doc ? node_at(*doc, key) : nullptr;
  if (n == nullptr || n->kind != NodeKind::scalar) return "(absent)";
  return std::string(n->text);
}

double json_item(const std::string& json, const std::string& key, std::size_t i) {
  config::Diagnostics diag("(json)");
  const auto doc = config::Document::parse(json, diag);
  const Node* n = doc ? node_at(*doc, key) : nullptr;
  if (n == nullptr || n->kind != NodeKind::sequence || i >= n->items.size()) return std::nan("");
  return number_of(n->items[i]);
}

}  // namespace sketchbot::test
