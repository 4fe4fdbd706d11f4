// A YAML file read into a tree of nodes that remember where they stood (libyaml underneath).
//
// Start-up code only. The tree is what the typed readers (yaml_reader.hpp) walk; it keeps every
// node's line and column so that errors can point at the exact place. Parsing rejects, with a
// file:line:column message: malformed YAML, more than one document, non-scalar mapping keys and
// duplicate keys. Aliases (*name) resolve to the anchored node (not to one that contains the alias,
// and within kMaxExpandedNodes expanded); merge keys (<<) are not special.
#pragma once

#include <cstdint>
#include <deque>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"

namespace sketchbot::config {

enum class NodeKind { scalar, sequence, mapping };

/// How a scalar was written. Only plain scalars can be numbers or booleans: "0.01" in quotes
/// is text, as YAML says.
enum class ScalarStyle { plain, quoted, block };

struct Node {
  NodeKind kind = NodeKind::scalar;
  Mark mark;
  // scalar
  std::string text;
  ScalarStyle style = ScalarStyle::plain;
  // sequence
  std::vector<const Node*> items;
  // mapping, in file order; keys are scalars
  std::vector<std::pair<const Node*, const Node*>> entries;

  [[nodiscard]] bool is_null() const {
    return kind == NodeKind::scalar && style == ScalarStyle::plain &&
           (text.empty() || text == "~" || text == "null" || text == "Null" || text == "NULL");
  }
};

/// The most nodes a document may stand for with every alias expanded (a plan of a million
/// points is about 3 million); beyond it parse() refuses, as it refuses an alias to a node
/// that contains it.
inline constexpr std::uint64_t kMaxExpandedNodes = 1ull << 24;

class Document {
 public:
  Document() = default;
  Document(const Document&) = delete;
  Document& operator=(const Document&) = delete;
  Document(Document&&) = default;
  Document& operator=(Document&&) = default;

  /// The document's root node; null for an empty file.
  [[nodiscard]] const Node* root() const { return root_; }

  /// Parses YAML text. `diag` names the file in messages. Returns nullopt after recording
  /// at least one error in `diag`.
  static std::optional<Document> parse(std::string_view text, Diagnostics& diag);

  /// Reads and parses a file; a file that cannot be read is an error at line 0.
  static std::optional<Document> load(const std::string& path, Diagnostics& diag);

 private:
  std::deque<Node> nodes_;  // stable addresses
  const Node* root_ = nullptr;
  friend class DocumentBuilder;
};

/// A short description of a node for messages: `'text'`, `a list` or `a mapping`.
std::string describe(const Node& node);

}  // namespace sketchbot::config
