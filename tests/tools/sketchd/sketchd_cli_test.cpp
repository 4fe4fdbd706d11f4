// sketchd's argument parser.
#include <CppUTest/TestHarness.h>

#include <string>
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
  STRCMP_EQUAL("--clock: 'fast' is not real or virtual", r.error().c_str());
  r = parse({"--config", "b.yaml", "--plan", "p", "--cycles", "0"});
  STRCMP_EQUAL("--cycles: '0' is not a whole number > 0", r.error().c_str());
  r = parse({"--config", "b.yaml", "--plan", "p", "--log"});
  STRCMP_EQUAL("--log needs a value", r.error().c_str());
  r = parse({"--config", "b.yaml", "--plan", "p", "--view", "80000"});
  STRCMP_EQUAL("--view: '80000' is not an integer in [0, 65535]", r.error().c_str());
  r = parse({"--config", "b.yaml", "--touch-off", "--at", "6cm,4cm"});
  STRCMP_EQUAL("--at: '6cm,4cm' is not X,Y in metres (table frame), e.g. --at 0.06,0.04",
               r.error().c_str());
  r = parse({"--config", "b.yaml", "--check=yes"});
  STRCMP_EQUAL("--check takes no value", r.error().c_str());
  r = parse({"--config", "b.yaml", "extra"});
  STRCMP_EQUAL("unknown argument 'extra' (see --help)", r.error().c_str());
  r = parse({"--config", "b.yaml", "--frobnicate=1"});
  STRCMP_EQUAL("unknown option --frobnicate=1 (see --help)", r.error().c_str());
}

TEST(SketchdCli, TouchOffPointsUpToEight) {
  std::vector<std::string_view> a = {"--config", "b.yaml", "--touch-off"};
  for (int i = 0; i < 8; ++i) a.insert(a.end(), {"--at", "0.05,0.04"});
  auto r = parse(a);
  CHECK_TRUE(r.ok());
  LONGS_EQUAL(8, r->touch_points_m.size());
  DOUBLES_EQUAL(0.04, r->touch_points_m[7][1], 0);
  a.insert(a.end(), {"--at", "0.05,0.04"});
  STRCMP_EQUAL("--at: at most 8 touch-off points", parse(a).error().c_str());
}

TEST(SketchdCli, TheHelpComesFromTheFlagsTable) {
  const std::string h = sketchd_usage();
  CHECK(h.starts_with("usage: sketchd --config FILE --check\n"));
  for (const char* flag :
       {"--config FILE", "--plan PLAN", "--check", "--log LOG.csv", "--stats S.json", "--clock C",
        "--cycles N", "--dry-run", "--resume S.json", "--view PORT", "--touch-off", "--at X,Y",
        "--write", "--version", "Exit codes: 0 drawn"})
    STRCMP_CONTAINS(flag, h.c_str());
}

TEST(SketchdCli, ConfigWithoutValue) {
  auto r = parse({"--check", "--config"});
  CHECK_FALSE(r.ok());
  STRCMP_EQUAL("--config needs a value", r.error().c_str());
  r = parse({"--config="});
  STRCMP_EQUAL("--config: '' is not a file name", r.error().c_str());
}

TEST(SketchdCli, DryRunAndResume) {
  auto r = parse({"--config", "c.yaml", "--plan", "p.yaml", "--dry-run", "--resume", "s.json"});
  CHECK_TRUE(r.ok());
  CHECK_TRUE(r->dry_run);
  STRCMP_EQUAL("s.json", r->resume_path.c_str());
  auto bad = parse({"--config", "c.yaml", "--plan", "p.yaml", "--resume"});
  CHECK_FALSE(bad.ok());
  STRCMP_EQUAL("--resume needs a value", bad.error().c_str());
}
