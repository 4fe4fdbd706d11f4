// The backend registry (hal/backends/setup.hpp's rows, factory.cpp's makers): every row's set-up
// loads and names its row, refuses an unknown key, summarises itself, builds its backend, and
// is documented in docs/config-format.md.
#include <CppUTest/TestHarness.h>

#include <set>
#include <string>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal::backends;

namespace {

// The row's set-up: its bundled example, or (mock) the loopback example with a mock backend.
std::string setup_text(const BackendRow& row) {
  if (!row.example.empty()) return test::read_file(test::source(std::string(row.example)));
  std::string yaml = test::read_file(test::source("config/loopback.yaml"));
  const auto at = yaml.find("\nbackend:");
  const auto next = yaml.find("\n\n", at + 1);
  return yaml.substr(0, at) + "\nbackend:\n  type: " + std::string(row.word) + "\n" +
         (next == std::string::npos ? std::string() : yaml.substr(next));
}

}  // namespace

TEST_GROUP(BackendRegistry){};

TEST(BackendRegistry, EveryRowLoadsRefusesUnknownKeysAndIsDocumented) {
  const std::string docs = test::read_file(test::source("docs/config-format.md"));
  std::set<std::string> words;
  LONGS_EQUAL(5, backend_rows().size());
  for (const BackendRow& row : backend_rows()) {
    const std::string word(row.word);
    CHECK_TEXT(words.insert(word).second, word.c_str());
    CHECK_TEXT(row.description.size() > 20, word.c_str());
    CHECK_TEXT(docs.find("`" + word + "`") != std::string::npos, word.c_str());
    // Its set-up loads and is this row's.
    const std::string yaml = setup_text(row);
    config::Diagnostics d(word + ".yaml");
    auto s = parse_setup(yaml, d);
    if (!s) FAIL((word + ": " + d.format_all()).c_str());
    STRCMP_EQUAL(word.c_str(), std::string(backend_row(s->backend).word).c_str());
    CHECK_TEXT(summary(*s).find(std::string(backend_type(s->backend)) + " (") != std::string::npos,
               word.c_str());
    LONGS_EQUAL(s->robot.joints.size(), start_angles(*s).size());
    // An unknown key in its backend block is refused, naming the key.
    std::string bad = yaml;
    bad.insert(bad.find("\nbackend:\n") + 10, "  frobnicate_key: 1\n");
    config::Diagnostics bd(word + ".yaml");
    CHECK_FALSE_TEXT(parse_setup(bad, bd).has_value(), word.c_str());
    STRCMP_CONTAINS("frobnicate_key", bd.format_all().c_str());
    // The factory builds it (nothing is opened before configure()).
    hal::VirtualClock clock;
    auto b = make_backend(*s, clock);
    if (!b) FAIL((word + ": " + b.error()).c_str());
  }
  // backend.type takes the words of rows with a reader; cia402 is a protocol, not a type.
  std::string yaml = test::read_file(test::source("config/loopback.yaml"));
  yaml.replace(yaml.find("type: loopback"), 14, "type: cia402");
  config::Diagnostics d("x.yaml");
  CHECK_FALSE(parse_setup(yaml, d).has_value());
  STRCMP_CONTAINS("loopback", d.format_all().c_str());
}
