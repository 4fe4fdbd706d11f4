#include "sketchbot/config/yaml_document.hpp"

#include <yaml.h>

#include <cerrno>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <sstream>
#include <unordered_map>

namespace sketchbot::config {
namespace {

Mark to_mark(const yaml_mark_t& m) {
  return Mark{static_cast<int>(m.line) + 1, static_cast<int>(m.column) + 1};
}

// RAII for libyaml's C objects.
struct Parser {
  yaml_parser_t p{};
  bool ok = false;
  Parser() { ok = yaml_parser_initialize(&p) != 0; }
  ~Parser() {
    if (ok) yaml_parser_delete(&p);
  }
  Parser(const Parser&) = delete;
  Parser& operator=(const Parser&) = delete;
};

struct Event {
  yaml_event_t e{};
  bool valid = false;
  ~Event() {
    if (valid) yaml_event_delete(&e);
  }
};

}  // namespace

class DocumentBuilder {
 public:
  DocumentBuilder(Document& doc, Diagnostics& diag) : doc_(doc), diag_(diag) {}

  bool run(std::string_view text) {
    Parser parser;
    if (!parser.ok) {
      diag_.error({}, "cannot initialise the YAML parser");
      return false;
    }
    yaml_parser_set_input_string(&parser.p, reinterpret_cast<const unsigned char*>(text.data()),
                                 text.size());
    int documents = 0;
    for (;;) {
      Event ev;
      if (yaml_parser_parse(&parser.p, &ev.e) == 0) {
        report_parser_error(parser.p);
        return false;
      }
      ev.valid = true;
      const yaml_event_type_t type = ev.e.type;
      const Mark mark = to_mark(ev.e.start_mark);
      switch (type) {
        case YAML_STREAM_END_EVENT:
          return true;
        case YAML_DOCUMENT_START_EVENT:
          if (++documents > 1) {
            diag_.error(mark, "expected a single YAML document, found a second one");
            return false;
          }
          break;
        case YAML_SCALAR_EVENT: {
          Node& n = make(NodeKind::scalar, mark, ev.e.data.scalar.anchor);
          n.text.assign(reinterpret_cast<const char*>(ev.e.data.scalar.value),
                        ev.e.data.scalar.length);
          switch (ev.e.data.scalar.style) {
            case YAML_SINGLE_QUOTED_SCALAR_STYLE:
            case YAML_DOUBLE_QUOTED_SCALAR_STYLE:
              n.style = ScalarStyle::quoted;
              break;
            case YAML_LITERAL_SCALAR_STYLE:
            case YAML_FOLDED_SCALAR_STYLE:
              n.style = ScalarStyle::block;
              break;
            default:
              n.style = ScalarStyle::plain;
          }
          if (!attach(n)) return false;
          break;
        }
        case YAML_SEQUENCE_START_EVENT: {
          Node& n = make(NodeKind::sequence, mark, ev.e.data.sequence_start.anchor);
          if (!attach(n)) return false;
          stack_.push_back(Open{&n, nullptr, expanded_nodes_ - 1});
          break;
        }
        case YAML_MAPPING_START_EVENT: {
          Node& n = make(NodeKind::mapping, mark, ev.e.data.mapping_start.anchor);
          if (!attach(n)) return false;
          stack_.push_back(Open{&n, nullptr, expanded_nodes_ - 1});
          break;
        }
        case YAML_SEQUENCE_END_EVENT:
        case YAML_MAPPING_END_EVENT: {
          const Open done = stack_.back();
          stack_.pop_back();
          expanded_[done.node] = expanded_nodes_ - done.expanded_before;
          break;
        }
        case YAML_ALIAS_EVENT: {
          const std::string name(reinterpret_cast<const char*>(ev.e.data.alias.anchor));
          auto it = anchors_.find(name);
          if (it == anchors_.end()) {
            diag_.error(mark, "unknown alias '*" + name + "'");
            return false;
          }
          // An alias to a node still open refers to itself: a cycle no reader could walk.
          const auto size = expanded_.find(it->second);
          if (it->second->kind != NodeKind::scalar && size == expanded_.end()) {
            diag_.error(mark, "alias '*" + name + "' refers to a node that contains it");
            return false;
          }
          // Aliases share nodes, but every reader walks them expanded: bound what they expand
          // to (a few kB of nested aliases can otherwise stand for 10^10 nodes).
          expanded_nodes_ += size == expanded_.end() ? 1 : size->second;
          if (expanded_nodes_ > kMaxExpandedNodes) {
            diag_.error(mark, "aliases expand the document past " +
                                  std::to_string(kMaxExpandedNodes) + " nodes; refused");
            return false;
          }
          if (!attach(*it->second)) return false;
          break;
        }
        default:
          break;
      }
    }
  }

 private:
  struct Open {
    Node* node;
    const Node* pending_key;            // mappings: key waiting for its value
    std::uint64_t expanded_before = 0;  // the count when it opened
  };

  Node& make(NodeKind kind, Mark mark, const yaml_char_t* anchor) {
    ++expanded_nodes_;
    Node& n = doc_.nodes_.emplace_back();
    n.kind = kind;
    n.mark = mark;
    if (anchor != nullptr) anchors_[reinterpret_cast<const char*>(anchor)] = &n;
    return n;
  }

  // Hooks a finished (or just opened) node into its parent.
  bool attach(const Node& n) {
    if (stack_.empty()) {
      doc_.root_ = &n;
      return true;
    }
    Open& top = stack_.back();
    if (top.node->kind == NodeKind::sequence) {
      top.node->items.push_back(&n);
      return true;
    }
    if (top.pending_key == nullptr) {
      if (n.kind != NodeKind::scalar) {
        diag_.error(n.mark, "mapping keys must be plain scalars, not " + describe(n));
        return false;
      }
      for (const auto& [key, value] : top.node->entries) {
        if (key->text == n.text) {
          diag_.error(n.mark, "duplicate key '" + n.text + "' (first at line " +
                                  std::to_string(key->mark.line) + ")");
          return false;
        }
      }
      top.pending_key = &n;
      return true;
    }
    top.node->entries.emplace_back(top.pending_key, &n);
    top.pending_key = nullptr;
    return true;
  }

  void report_parser_error(const yaml_parser_t& p) {
    std::string msg = "malformed YAML: ";
    msg += p.problem != nullptr ? p.problem : "unknown error";
    if (p.context != nullptr) {
      msg += " (";
      msg += p.context;
      msg += " at line " + std::to_string(p.context_mark.line + 1) + ")";
    }
    Mark m = to_mark(p.problem_mark);
    if (p.error == YAML_READER_ERROR) {
      // Reader errors (bad encoding) carry a byte offset, not a line.
      msg += " at byte " + std::to_string(p.problem_offset);
      m = Mark{};
    }
    diag_.error(m, msg);
  }

  Document& doc_;
  Diagnostics& diag_;
  std::vector<Open> stack_;
  std::unordered_map<std::string, const Node*> anchors_;
  std::unordered_map<const Node*, std::uint64_t> expanded_;  // closed collections' sizes
  std::uint64_t expanded_nodes_ = 0;  // the document's size with every alias expanded
};

std::optional<Document> Document::parse(std::string_view text, Diagnostics& diag) {
  Document doc;
  DocumentBuilder builder(doc, diag);
  if (!builder.run(text)) return std::nullopt;
  return doc;
}

std::optional<Document> Document::load(const std::string& path, Diagnostics& diag) {
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    diag.error({}, std::string("cannot open: ") + std::strerror(errno));
    return std::nullopt;
  }
  std::ostringstream ss;
  ss << in.rdbuf();
  if (in.bad()) {
    diag.error({}, std::string("cannot read: ") + std::strerror(errno));
    return std::nullopt;
  }
  return parse(ss.str(), diag);
}

std::string describe(const Node& node) {
  switch (node.kind) {
    case NodeKind::sequence:
      return "a list";
    case NodeKind::mapping:
      return "a mapping";
    case NodeKind::scalar:
      break;
  }
  if (node.is_null()) return "nothing (null)";
  std::string t = node.text.size() > 40 ? node.text.substr(0, 40) + "..." : node.text;
  return node.style == ScalarStyle::quoted ? "the quoted text \"" + t + "\"" : "'" + t + "'";
}

}  // namespace sketchbot::config
