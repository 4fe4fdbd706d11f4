// The tests' one JSON reader: a stats or report file read as a document (config's YAML reader
// reads JSON, which is YAML), and a number found in it by key.
#pragma once

#include <string>

namespace sketchbot::test {

/// The number at `key` in the JSON text: a dotted path from the root ("tone.ssim"; a list's items
/// by number, "tone.faces.0.ssim"), or a bare key found depth-first in the file's order (its first
/// occurrence, at any depth). NaN when the text is not JSON, the key is absent, or its value is not
/// a number.
double json_number(const std::string& json, const std::string& key);

}  // namespace sketchbot::test
