// Editing a set-up file in place the way a person would: one value (or one block) replaced,
// every other line, comment and blank kept as it was. For `--write` of sketchd --touch-off and
// sketch-calibrate teach. The edited text is parsed again by the caller before it is written.
#pragma once

#include <string>
#include <string_view>

#include "sketchbot/core/result.hpp"

namespace sketchbot::tools {

/// `text` with the value of `section.key` (a top-level mapping, a plain scalar key in it)
/// replaced by `value`, the line's comment kept (or, when `comment` is given, replaced by it).
/// Fails naming what is missing.
Result<std::string> set_yaml_scalar(std::string_view text, std::string_view section,
                                    std::string_view key, std::string_view value,
                                    std::string_view comment = {});

/// `text` with the top-level block `section:` (its line and every indented, blank or comment
/// line after it up to the next top-level key) replaced by `block` (which starts with
/// "section:" and ends with a newline); appended at the end when there is none.
std::string replace_yaml_block(std::string_view text, std::string_view section,
                               std::string_view block);

/// The edited set-up `text` of `path` parsed as a set-up and, when it is one, written over
/// the file atomically: "" or why it was not written (the parse's messages or the write's),
/// ending in a newline.
std::string write_setup_checked(const std::string& path, const std::string& text);

/// `text` with a line `key: value   # comment` added after the first `after:` line of the
/// top-level block `section:` (at that line's indent). Fails naming what is missing.
Result<std::string> add_yaml_key_after(std::string_view text, std::string_view section,
                                       std::string_view after, std::string_view key,
                                       std::string_view value, std::string_view comment);

/// `text` with the line `key: ...` of the item of the top-level sequence `section:` whose
/// `name:` is `item` replaced by `key: value` (and `# comment` when given); the line is added
/// at the item's end when it has none. Fails naming what is missing.
Result<std::string> set_yaml_item_key(std::string_view text, std::string_view section,
                                      std::string_view item, std::string_view key,
                                      std::string_view value, std::string_view comment);

}  // namespace sketchbot::tools
