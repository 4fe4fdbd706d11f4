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

namespace {
const char* kJoints =
    "joints:\n"
    "  - name: A\n"
    "    pid: {kp: 1}\n"
    "    model: {inertia_kg_m2: 0.004}   # PLACEHOLDER\n"
    "\n"
    "  # the second\n"
    "  - name: \"B\"\n"
    "    pid: {kp: 2}\n"
    "  - name: C\n"
    "    model:\n"
    "      inertia_kg_m2: 0.001\n"
    "      coulomb_nm: 0.002\n"
    "    pid: {kp: 3}\n"
    "table: {}\n";
}  // namespace

TEST(YamlEdit, AnItemsKeyIsReplacedAddedOrNamedMissing) {
  // Replaced, with its comment.
  auto a = set_yaml_item_key(kJoints, "joints", "A", "model", "{inertia_kg_m2: 0.008}", "MEASURED");
  CHECK(a.ok());
  std::string want = kJoints;
  want.replace(want.find("    model: {inertia_kg_m2: 0.004}   # PLACEHOLDER\n"),
               std::string("    model: {inertia_kg_m2: 0.004}   # PLACEHOLDER\n").size(),
               "    model: {inertia_kg_m2: 0.008}   # MEASURED\n");
  STRCMP_EQUAL(want.c_str(), a->c_str());
  // Added at the item's end (a quoted name is the name), not after the next item's comment.
  auto b = set_yaml_item_key(kJoints, "joints", "B", "model", "{coulomb_nm: 1}", "");
  CHECK(b.ok());
  want = kJoints;
  want.insert(want.find("  - name: C\n"), "    model: {coulomb_nm: 1}\n");
  STRCMP_EQUAL(want.c_str(), b->c_str());
  // A block-style value goes with its key.
  auto c = set_yaml_item_key(kJoints, "joints", "C", "model", "{inertia_kg_m2: 2}", "");
  CHECK(c.ok());
  want = kJoints;
  const std::size_t from = want.find("    model:\n      inertia");
  want.replace(from, want.find("    pid: {kp: 3}") - from, "    model: {inertia_kg_m2: 2}\n");
  STRCMP_EQUAL(want.c_str(), c->c_str());
  auto d = set_yaml_item_key(kJoints, "joints", "D", "model", "{}", "");
  CHECK(!d.ok());
  STRCMP_EQUAL("its 'joints:' has no entry named 'D'", d.error().c_str());
  CHECK(!set_yaml_item_key(kJoints, "arm", "A", "model", "{}", "").ok());
}

TEST(YamlEdit, AKeyIsAddedAfterAnotherInItsBlock) {
  auto a = add_yaml_key_after(kText, "calibration", "method", "extra", "[1, 2]", "why");
  CHECK(a.ok());
  std::string want = kText;
  want.insert(want.find("  # a comment inside"), "  extra: [1, 2]   # why\n");
  STRCMP_EQUAL(want.c_str(), a->c_str());
  CHECK(!add_yaml_key_after(kText, "table", "method", "extra", "1", "").ok());
  // A scalar's comment replaced when one is given.
  auto b = set_yaml_scalar(kText, "table", "drawing_height_m", "0.001", "MEASURED");
  CHECK(b.ok());
  CHECK(b->find("  drawing_height_m: 0.001 ") != std::string::npos);
  CHECK(b->find("# MEASURED\n") != std::string::npos);
  CHECK(b->find("the paper") == std::string::npos);
}
