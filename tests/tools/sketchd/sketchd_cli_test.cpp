// sketchd's argument parser.
#include <CppUTest/TestHarness.h>

#include <string_view>
#include <vector>

#include "sketchd/sketchd_cli.hpp"

using namespace sketchbot::tools;

namespace {
sketchbot::Result<SketchdOptions> parse(std::vector<std::string_view> a) {
  return parse_sketchd_args(a);
}
}  // namespace

TEST_GROUP(SketchdCli){};

TEST(SketchdCli, ConfigAndCheck) {
  auto r = parse({"--config", "a.yaml", "--check"});
  CHECK_TRUE(r.ok());
  STRCMP_EQUAL("a.yaml", r->config_path.c_str());
  CHECK_TRUE(r->check_only);
}

TEST(SketchdCli, EqualsForm) {
  auto r = parse({"--config=b.yaml", "--plan=p.yaml", "--clock=virtual", "--cycles=50"});
  CHECK_TRUE(r.ok());
  STRCMP_EQUAL("b.yaml", r->config_path.c_str());
  STRCMP_EQUAL("p.yaml", r->plan_path.c_str());
  CHECK_FALSE(r->check_only);
  CHECK_FALSE(*r->real_clock);
  CHECK_EQUAL(50u, r->cycles);
}

TEST(SketchdCli, DrawingNeedsAPlan) {
  auto r = parse({"--config", "b.yaml"});
  CHECK_FALSE(r.ok());
  STRCMP_EQUAL("--plan PLAN is required to draw (or give --check)", r.error().c_str());
}

TEST(SketchdCli, BadValuesAreNamed) {
  auto r = parse({"--config", "b.yaml", "--plan", "p", "--clock", "fast"});
  STRCMP_EQUAL("--clock needs 'real' or 'virtual'", r.error().c_str());
  r = parse({"--config", "b.yaml", "--plan", "p", "--cycles", "0"});
  STRCMP_EQUAL("--cycles needs a whole number > 0", r.error().c_str());
  r = parse({"--config", "b.yaml", "--plan", "p", "--log"});
  STRCMP_EQUAL("--log needs a file name", r.error().c_str());
}

TEST(SketchdCli, ConfigWithoutValue) {
  auto r = parse({"--check", "--config"});
  CHECK_FALSE(r.ok());
  STRCMP_EQUAL("--config needs a file name", r.error().c_str());
  r = parse({"--config="});
  STRCMP_EQUAL("--config needs a file name", r.error().c_str());
}

TEST(SketchdCli, DryRunAndResume) {
  auto r = parse({"--config", "c.yaml", "--plan", "p.yaml", "--dry-run", "--resume", "s.json"});
  CHECK_TRUE(r.ok());
  CHECK_TRUE(r->dry_run);
  STRCMP_EQUAL("s.json", r->resume_path.c_str());
  auto bad = parse({"--config", "c.yaml", "--plan", "p.yaml", "--resume"});
  CHECK_FALSE(bad.ok());
  STRCMP_EQUAL("--resume needs a file name", bad.error().c_str());
}
