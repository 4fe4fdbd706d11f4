#include "common/yaml_edit.hpp"

#include "common/cli_support.hpp"
#include "sketchbot/hal/backends/setup.hpp"

#include <vector>

namespace sketchbot::tools {

namespace {

std::vector<std::string_view> lines_of(std::string_view text) {
  std::vector<std::string_view> out;
  std::size_t pos = 0;
  while (pos < text.size()) {
    const std::size_t nl = text.find('\n', pos);
    const std::size_t end = nl == std::string_view::npos ? text.size() : nl + 1;
    out.push_back(text.substr(pos, end - pos));
    pos = end;
  }
  return out;
}

// A top-level key's line: "name:" at column 0.
bool is_top_key(std::string_view line, std::string_view name) {
  return line.size() > name.size() && line.substr(0, name.size()) == name &&
         line[name.size()] == ':';
}
// A line that ends a top-level block: something at column 0 that is not a comment.
bool is_top_level(std::string_view line) {
  return !line.empty() && line[0] != ' ' && line[0] != '\t' && line[0] != '#' && line[0] != '\n' &&
         line[0] != '\r';
}

}  // namespace

Result<std::string> set_yaml_scalar(std::string_view text, std::string_view section,
                                    std::string_view key, std::string_view value,
                                    std::string_view comment) {
  const auto lines = lines_of(text);
  std::string out;
  bool in_section = false, found_section = false, done = false;
  for (std::string_view line : lines) {
    if (is_top_level(line)) in_section = is_top_key(line, section);
    found_section = found_section || in_section;
    if (in_section && !done) {
      const std::size_t indent = line.find_first_not_of(' ');
      if (indent != std::string_view::npos && indent > 0 &&
          line.substr(indent, key.size()) == key && line.size() > indent + key.size() &&
          line[indent + key.size()] == ':') {
        // key: VALUE   # comment  → key: value   # comment (the comment where it was)
        const std::size_t v0 = indent + key.size() + 1;
        const std::size_t hash = line.find(" #", v0);
        std::string rest =
            hash == std::string_view::npos ? std::string("\n") : std::string(line.substr(hash));
        if (!comment.empty()) rest = " # " + std::string(comment) + "\n";
        std::string head = std::string(line.substr(0, v0)) + " " + std::string(value);
        if (hash != std::string_view::npos) {
          // Keep the comment's column when the new value fits before it.
          while (head.size() < hash) head += ' ';
        }
        out += head;
        out += rest;
        if (rest.back() != '\n') out += '\n';
        done = true;
        continue;
      }
    }
    out += line;
  }
  if (!found_section) return fail("it has no top-level '" + std::string(section) + ":' block");
  if (!done) {
    return fail("its '" + std::string(section) + ":' block has no '" + std::string(key) +
                ":' line");
  }
  return out;
}

std::string replace_yaml_block(std::string_view text, std::string_view section,
                               std::string_view block) {
  const auto lines = lines_of(text);
  std::string out;
  bool in_section = false, replaced = false;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    std::string_view line = lines[i];
    if (is_top_level(line)) {
      in_section = is_top_key(line, section);
      if (in_section) {
        out += block;
        replaced = true;
        continue;
      }
    }
    if (in_section) {
      // Blank lines and column-0 comments right before the next top-level key belong to it,
      // not to this block.
      auto loose = [](std::string_view l) {
        return l.empty() || l[0] == '#' || l[0] == '\n' || l == "\r\n";
      };
      if (loose(line)) {
        std::size_t j = i;
        while (j < lines.size() && loose(lines[j])) ++j;
        if (j >= lines.size() || is_top_level(lines[j])) {
          in_section = false;
          out += line;
        }
      }
      continue;
    }
    out += line;
  }
  if (!replaced) {
    if (!out.empty() && out.back() != '\n') out += '\n';
    out += block;
  }
  return out;
}

namespace {

std::size_t indent_of(std::string_view line) {
  const std::size_t i = line.find_first_not_of(' ');
  return i == std::string_view::npos ? line.size() : i;
}
bool is_blank_or_comment(std::string_view line) {
  const std::size_t i = line.find_first_not_of(" \t\r\n");
  return i == std::string_view::npos || line[i] == '#';
}
// A line with `key:` at column `at`.
bool has_key(std::string_view line, std::size_t at, std::string_view key) {
  return line.size() > at + key.size() && line.substr(at, key.size()) == key &&
         line[at + key.size()] == ':';
}
// The plain value of `key:` on a line at column `at` ("" when the line is not that key).
std::string value_of(std::string_view line, std::size_t at, std::string_view key) {
  if (!has_key(line, at, key)) return "";
  std::string_view v = line.substr(at + key.size() + 1);
  const std::size_t hash = v.find(" #");
  if (hash != std::string_view::npos) v = v.substr(0, hash);
  const std::size_t b = v.find_first_not_of(" \t\"'");
  const std::size_t e = v.find_last_not_of(" \t\r\n\"'");
  return b == std::string_view::npos ? "" : std::string(v.substr(b, e - b + 1));
}

}  // namespace

Result<std::string> set_yaml_item_key(std::string_view text, std::string_view section,
                                      std::string_view item, std::string_view key,
                                      std::string_view value, std::string_view comment) {
  const auto lines = lines_of(text);
  // The section's lines, and its items: each starts at a "- " line at the items' indent.
  std::size_t begin = lines.size(), end = lines.size();
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (begin == lines.size()) {
      if (is_top_key(lines[i], section)) begin = i + 1;
    } else if (is_top_level(lines[i])) {
      end = i;
      break;
    }
  }
  if (begin == lines.size()) return fail("it has no top-level '" + std::string(section) + ":'");
  std::size_t dash = std::string_view::npos, first = end, last = end;
  for (std::size_t i = begin; i < end; ++i) {
    const std::size_t at = indent_of(lines[i]);
    if (at >= lines[i].size() || lines[i][at] != '-') continue;
    if (dash == std::string_view::npos) dash = at;
    if (at != dash) continue;
    if (first != end) {
      last = i;
      break;
    }
    // This item's name: on the dash line ("- name: X") or a line of its own.
    std::size_t j = i;
    std::string name = value_of(lines[i], at + 2, "name");
    while (name.empty() && ++j < end &&
           !(indent_of(lines[j]) <= dash && !is_blank_or_comment(lines[j])))
      name = value_of(lines[j], dash + 2, "name");
    if (name == item) first = i;
  }
  if (first == end) {
    return fail("its '" + std::string(section) + ":' has no entry named '" + std::string(item) +
                "'");
  }
  const std::string line =
      std::string(dash + 2, ' ') + std::string(key) + ": " + std::string(value) +
      (comment.empty() ? std::string() : "   # " + std::string(comment)) + "\n";
  std::size_t at_line = lines.size(), insert_after = first;
  for (std::size_t i = first; i < last; ++i) {
    if (has_key(lines[i], dash + 2, key) && at_line == lines.size()) at_line = i;
    if (!is_blank_or_comment(lines[i])) insert_after = i;
  }
  // A block-style value's own lines (deeper than the key) go with it.
  std::size_t skip_to = at_line;
  if (at_line < lines.size()) {
    while (skip_to + 1 < last &&
           (indent_of(lines[skip_to + 1]) > dash + 2 || is_blank_or_comment(lines[skip_to + 1])) &&
           !(is_blank_or_comment(lines[skip_to + 1]) && indent_of(lines[skip_to + 1]) <= dash + 2))
      ++skip_to;
  }
  std::string out;
  for (std::size_t i = 0; i < lines.size(); ++i) {
    if (i == at_line) {
      out += i == first ? std::string(dash, ' ') + "- " + line.substr(dash + 2) : line;
      continue;
    }
    if (i > at_line && i <= skip_to) continue;
    out += lines[i];
    if (at_line == lines.size() && i == insert_after) {
      if (out.back() != '\n') out += '\n';
      out += line;
    }
  }
  return out;
}

Result<std::string> add_yaml_key_after(std::string_view text, std::string_view section,
                                       std::string_view after, std::string_view key,
                                       std::string_view value, std::string_view comment) {
  const auto lines = lines_of(text);
  std::string out;
  bool in_section = false, done = false;
  for (std::string_view line : lines) {
    if (is_top_level(line)) in_section = is_top_key(line, section);
    out += line;
    const std::size_t at = indent_of(line);
    if (in_section && !done && at > 0 && has_key(line, at, after)) {
      if (out.back() != '\n') out += '\n';
      out += std::string(at, ' ') + std::string(key) + ": " + std::string(value) +
             (comment.empty() ? std::string() : "   # " + std::string(comment)) + "\n";
      done = true;
    }
  }
  if (!done) {
    return fail("its '" + std::string(section) + ":' block has no '" + std::string(after) +
                ":' line");
  }
  return out;
}

std::string write_setup_checked(const std::string& path, const std::string& text) {
  config::Diagnostics check(path);
  if (!hal::backends::parse_setup(text, check)) return check.format_all();
  if (const Result<> w = write_file_atomically(path, text); !w) return w.error() + "\n";
  return "";
}

}  // namespace sketchbot::tools
