// Typed reads from YAML: what counts as a number, an integer, a boolean.
#include <CppUTest/TestHarness.h>

#include <optional>
#include <string>

#include "sketchbot/config/yaml_reader.hpp"

using namespace sketchbot::config;

namespace {

struct Fixture {
  Diagnostics diag{"r.yaml"};
  std::optional<Document> doc;
  Reader reader{diag};
  const Node& value(const std::string& yaml_value) {
    doc = Document::parse("v: " + yaml_value + "\n", diag);
    if (!doc) FAIL(diag.format_all().c_str());
    return *doc->root()->entries.at(0).second;
  }
};

}  // namespace

TEST_GROUP(YamlReader) {
  Fixture f;
};

TEST(YamlReader, DecimalAndExponentNumbers) {
  DOUBLES_EQUAL(0.01, *f.reader.number(f.value("0.01"), "v"), 0);
  DOUBLES_EQUAL(-2.5e-3, *f.reader.number(f.value("-2.5e-3"), "v"), 0);
  DOUBLES_EQUAL(3.0, *f.reader.number(f.value("+3"), "v"), 0);
  DOUBLES_EQUAL(7.0, *f.reader.number(f.value("7"), "v"), 0);
  CHECK_TRUE(f.diag.ok());
}

TEST(YamlReader, NotNumbers) {
  CHECK_FALSE(f.reader.number(f.value("1.0.0"), "v"));
  CHECK_FALSE(f.reader.number(f.value("0x10"), "v"));
  CHECK_FALSE(f.reader.number(f.value("~"), "v"));
  CHECK_FALSE(f.reader.number(f.value("'1'"), "v"));
  CHECK_FALSE(f.reader.number(f.value("[1]"), "v"));
  CHECK_FALSE(f.reader.number(f.value(".Inf"), "v"));
  CHECK_FALSE(f.reader.number(f.value("NaN"), "v"));
  LONGS_EQUAL(7, f.diag.errors().size());
  STRCMP_EQUAL("v: expected a number, got nothing (null)", f.diag.errors()[2].message.c_str());
  STRCMP_EQUAL("v: expected a number, got a list", f.diag.errors()[4].message.c_str());
  STRCMP_EQUAL("v: expected a finite number, got '.Inf'", f.diag.errors()[5].message.c_str());
}

TEST(YamlReader, Integers) {
  LONGS_EQUAL(42, *f.reader.integer(f.value("42"), "v"));
  LONGS_EQUAL(-7, *f.reader.integer(f.value("-7"), "v"));
  LONGS_EQUAL(0x1FF, *f.reader.integer(f.value("0x1FF"), "v"));
  CHECK_FALSE(f.reader.integer(f.value("1.5"), "v"));
  CHECK_FALSE(f.reader.integer(f.value("99999999999999999999"), "v"));
  CHECK_FALSE(f.reader.integer(f.value("+"), "v"));
  LONGS_EQUAL(3, f.diag.errors().size());
}

TEST(YamlReader, IntegerRange) {
  CHECK_FALSE(f.reader.integer_in(f.value("100"), "v", 0, 99));
  STRCMP_EQUAL("v: 100 is out of range [0, 99]", f.diag.errors()[0].message.c_str());
}

TEST(YamlReader, Booleans) {
  CHECK_TRUE(*f.reader.boolean(f.value("true"), "v"));
  CHECK_FALSE(*f.reader.boolean(f.value("False"), "v"));
  CHECK_FALSE(f.reader.boolean(f.value("yes"), "v"));
  CHECK_FALSE(f.reader.boolean(f.value("'true'"), "v"));
  LONGS_EQUAL(2, f.diag.errors().size());
}

TEST(YamlReader, ErrorPositionIsTheValue) {
  CHECK_FALSE(f.reader.number(f.value("abc"), "v"));
  LONGS_EQUAL(1, f.diag.errors()[0].mark.line);
  LONGS_EQUAL(4, f.diag.errors()[0].mark.column);
  STRCMP_EQUAL("r.yaml:1:4: v: expected a number, got 'abc'",
               f.diag.format(f.diag.errors()[0]).c_str());
}

TEST(YamlReader, FixedLists) {
  auto a = f.reader.numbers<3>(f.value("[1, 2, 3]"), "v");
  CHECK_TRUE(a.has_value());
  DOUBLES_EQUAL(3.0, (*a)[2], 0);
  CHECK_FALSE(f.reader.numbers<3>(f.value("[1, 2]"), "v"));
  STRCMP_EQUAL("v: expected a list of 3 numbers, got a list of 2",
               f.diag.errors()[0].message.c_str());
  CHECK_FALSE(f.reader.numbers<2>(f.value("[1, x]"), "v"));
  STRCMP_EQUAL("v[1]: expected a number, got 'x'", f.diag.errors()[1].message.c_str());
}

TEST(YamlReader, ErrorsAreCappedAndTheRestCounted) {
  for (std::size_t i = 0; i < Diagnostics::kMaxErrors + 3; ++i) f.diag.error({1, 1}, "e");
  LONGS_EQUAL(Diagnostics::kMaxErrors, f.diag.errors().size());
  CHECK_TRUE(f.diag.truncated());
  STRCMP_CONTAINS("r.yaml: 3 more error(s) not shown", f.diag.format_all().c_str());
}

TEST(YamlReader, NonScalarKeysAreRejected) {
  Diagnostics d("k.yaml");
  CHECK_FALSE(Document::parse("? [a, b]\n: 1\n", d).has_value());
  STRCMP_CONTAINS("k.yaml:1:3: mapping keys must be plain scalars", d.format_all().c_str());
}

TEST(YamlReader, UnknownAliasIsAnError) {
  Diagnostics d("k.yaml");
  CHECK_FALSE(Document::parse("a: *nowhere\n", d).has_value());
  STRCMP_CONTAINS("k.yaml:1:4: unknown alias '*nowhere'", d.format_all().c_str());
}

TEST(YamlReader, AnAliasToANodeThatContainsItIsRefused) {
  Diagnostics d("k.yaml");
  CHECK_FALSE(Document::parse("a: &loop [1, *loop]\n", d).has_value());
  STRCMP_CONTAINS("k.yaml:1:14: alias '*loop' refers to a node that contains it",
                  d.format_all().c_str());
  Diagnostics m("m.yaml");
  CHECK_FALSE(Document::parse("a: &m {b: {c: *m}}\n", m).has_value());
  STRCMP_CONTAINS("alias '*m' refers to a node that contains it", m.format_all().c_str());
}

TEST(YamlReader, NestedAliasesThatExpandToBillionsOfNodesAreRefused) {
  // Each level lists the one before ten times: 10 levels stand for 10^10 points, in 600 bytes.
  std::string text = "l0: &l0 [[0.1, 0.1]]\n";
  for (int k = 1; k <= 10; ++k) {
    const std::string p = "*l" + std::to_string(k - 1);
    text += "l" + std::to_string(k) + ": &l" + std::to_string(k) + " [";
    for (int i = 0; i < 10; ++i) {
      if (i > 0) text += ", ";
      text += p;
    }
    text += "]\n";
  }
  CHECK(text.size() < 1000);
  Diagnostics d("bomb.yaml");
  CHECK_FALSE(Document::parse(text, d).has_value());
  STRCMP_CONTAINS("aliases expand the document past 16777216 nodes; refused",
                  d.format_all().c_str());
  // The same pattern a few levels deep stays allowed: aliases are legitimate YAML.
  Diagnostics ok("ok.yaml");
  CHECK(Document::parse("l0: &l0 [[0.1, 0.1]]\nl1: &l1 [*l0, *l0, *l0]\nl2: [*l1, *l1, *l1]\n", ok)
            .has_value());
}
