// sketch-jitter's latency picture (--plot, --overlay), run as a process, and the cyclictest
// histogram reader on good and bad files.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "support/json.hpp"
#include "support/process.hpp"

using namespace sketchbot::test;

namespace {

bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}

std::size_t occurrences(const std::string& text, const std::string& part) {
  std::size_t n = 0;
  for (auto at = text.find(part); at != std::string::npos; at = text.find(part, at + 1)) ++n;
  return n;
}

// A figure of sketch-jitter's --stats: `block.key` of the JSON document.
double figure(const std::string& json, const std::string& block, const std::string& key) {
  const double v = sketchbot::test::json_number(json, block + "." + key);
  if (std::isnan(v)) FAIL(("no " + block + "." + key).c_str());
  return v;
}

}  // namespace

TEST_GROUP(SketchJitter) {
  std::string dir;
  void setup() override {
    dir = temp_dir("sketch-jitter");
  }
  void teardown() override {
    std::filesystem::remove_all(dir);
  }
};

TEST(SketchJitter, PlotsItsHistogramsWithTheFiguresOfItsStatsAndACyclictestOverlay) {
  // A cyclictest histogram as `cyclictest -q -h N` writes it, with its stderr line mixed in:
  // 3 samples at 10 µs, 1 at 12 µs → min 10, p50 11, p99 13, max 13 (upper bin edges).
  std::ofstream(dir + "/ct.txt") << "defaulting realtime priority to 2\n# Histogram\n"
                                 << "000009 000000\n000010 000003\n000011 000000\n"
                                 << "000012 000001\n# Total: 000000004\n";
  const auto r = run_process(
      bin("sketch-jitter"),
      {"--config", source("config/loopback.yaml"), "--no-backend", "--cycles", "100", "--plot",
       dir + "/j.svg", "--stats", dir + "/j.json", "--overlay", "cyclictest=" + dir + "/ct.txt"});
  if (r.exit_code != 0) FAIL((r.out + r.err).c_str());
  const std::string svg = read_file(dir + "/j.svg");
  const std::string json = read_file(dir + "/j.json");
  CHECK(svg.starts_with("<svg ") && svg.ends_with("</svg>\n"));
  // Real clock: wake-up latency, compute and the overlay.
  LONGS_EQUAL(3, occurrences(svg, "class=\"series\""));
  CHECK(contains(svg, "period 10000 µs"));
  CHECK(contains(svg, ">overrun "));
  for (const char* mark : {">min<", ">p50<", ">p99<", ">max<"}) {
    LONGS_EQUAL(3, occurrences(svg, mark));
  }
  char want[128];
  std::snprintf(want, sizeof want, "compute (wake-up to commands written): min %.0f, p50 %.0f",
                figure(json, "compute", "min_us"), figure(json, "compute", "p50_us"));
  CHECK_TEXT(contains(svg, want), want);
  std::snprintf(want, sizeof want, "p99 %.0f,", figure(json, "wake_latency", "p99_us"));
  CHECK_TEXT(contains(svg, want), want);
  CHECK(contains(svg, "cyclictest: min 10, p50 11, p99 13, max 13 µs"));
}

TEST(SketchJitter, ABadOverlayIsNamedByFileAndLineAndNothingRuns) {
  std::ofstream(dir + "/bad.txt") << "# Histogram\n000001 000002\n000002 two\n";
  auto r = run_process(bin("sketch-jitter"),
                       {"--config", source("config/loopback.yaml"), "--no-backend", "--overlay",
                        "ct=" + dir + "/bad.txt", "--plot", dir + "/j.svg"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK_TEXT(contains(r.err, dir + "/bad.txt:3: expected counts after the µs bin"), r.err.c_str());
  CHECK(!std::filesystem::exists(dir + "/j.svg"));
  std::ofstream(dir + "/empty.txt") << "# nothing\n";
  r = run_process(bin("sketch-jitter"), {"--config", source("config/loopback.yaml"), "--overlay",
                                         "ct=" + dir + "/empty.txt"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "empty.txt: no histogram rows"));
  r = run_process(bin("sketch-jitter"),
                  {"--config", source("config/loopback.yaml"), "--overlay", "no-label"});
  LONGS_EQUAL(2, r.exit_code);
  CHECK_TEXT(contains(r.err, "is not LABEL=FILE"), r.err.c_str());
}
