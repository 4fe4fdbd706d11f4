#include "common/yaml_edit.hpp"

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
                                    std::string_view key, std::string_view value) {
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
        std::string_view rest =
            hash == std::string_view::npos ? std::string_view("\n") : line.substr(hash);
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

}  // namespace sketchbot::tools
