// The tests' one JSON reader: a stats or report file read as a document (config's YAML reader
// reads JSON, which is YAML), and a number found in it by key.
#pragma once

#include <cstddef>
#include <string>

namespace sketchbot::test {

/// The number at `key` in the JSON text: a dotted path from the root ("tone.ssim"; a list's items
/// by number, "tone.faces.0.ssim"), or a bare key found depth-first in the file's order (its first
/// occurrence, at any depth). NaN when the text is not JSON, the key is absent, or its value is not
/// a number.
double json_number(const std::string& json, const std::string& key);
/// The scalar at `key` (found as json_number finds it) as its text: a string's characters, or
/// `true`, `false`, `null`, a number as written. "(absent)" when the text is not JSON, the key
/// is absent or its value is not a scalar.
std::string json_text(const std::string& json, const std::string& key);
/// The i-th number of the list at `key`; NaN as json_number.
double json_item(const std::string& json, const std::string& key, std::size_t i);

}  // namespace sketchbot::test
