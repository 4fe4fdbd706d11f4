// Editing a set-up file in place: one value or one block replaced, everything else kept.
#include <CppUTest/TestHarness.h>

#include <string>

#include "common/yaml_edit.hpp"

using namespace sketchbot::tools;

namespace {
const char* kText =
    "# robot\n"
    "table:\n"
    "  region_m: {x: [0.0, 0.12], y: [0.0, 0.08]}\n"
    "  drawing_height_m: 0.0          # the paper\n"
    "  pen_up_lift_m: 0.01\n"
    "\n"
    "# how the table sits\n"
    "calibration:\n"
    "  method: lsq\n"
    "  # a comment inside\n"
    "  point_pairs: []\n"
    "\n"
    "# the loop\n"
    "loop:\n"
    "  drawing_height_m: 9            # not the table's\n";
}  // namespace

TEST_GROUP(YamlEdit){};

TEST(YamlEdit, AScalarIsReplacedAndItsCommentStaysWhereItWas) {
  auto r = set_yaml_scalar(kText, "table", "drawing_height_m", "0.00245");
  CHECK_TEXT(r.ok(), r.ok() ? "" : r.error().c_str());
  std::string want = kText;
  want.replace(want.find("  drawing_height_m: 0.0          # the paper"),
               std::string("  drawing_height_m: 0.0          # the paper").size(),
               "  drawing_height_m: 0.00245      # the paper");
  STRCMP_EQUAL(want.c_str(), r->c_str());
}

TEST(YamlEdit, AMissingSectionOrKeyIsNamed) {
  auto a = set_yaml_scalar(kText, "tool", "pen_offset_m", "1");
  CHECK(!a.ok());
  STRCMP_EQUAL("it has no top-level 'tool:' block", a.error().c_str());
  auto b = set_yaml_scalar(kText, "table", "x_min_m", "1");
  CHECK(!b.ok());
  STRCMP_EQUAL("its 'table:' block has no 'x_min_m:' line", b.error().c_str());
}

TEST(YamlEdit, ABlockIsReplacedUpToTheNextTopLevelKeyAndItsComments) {
  const std::string r = replace_yaml_block(kText, "calibration", "calibration:\n  method: svd\n");
  std::string want = kText;
  const std::size_t from = want.find("calibration:\n");
  const std::size_t to = want.find("\n# the loop\n");
  want.replace(from, to - from, "calibration:\n  method: svd\n");
  STRCMP_EQUAL(want.c_str(), r.c_str());
  // None yet: appended.
  const std::string added = replace_yaml_block("table: {}\n", "calibration", "calibration: {}\n");
  STRCMP_EQUAL("table: {}\ncalibration: {}\n", added.c_str());
}
