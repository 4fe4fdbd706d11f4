// The flag table (tools/common/flags.hpp): parsing, its errors, and --help from the same table.
#include "common/flags.hpp"

#include <CppUTest/TestHarness.h>

#include <cmath>

using namespace sketchbot;
using tools::Flags;

TEST_GROUP(Flags) {
  std::string file, word;
  double mm = 0;
  int n = 3;
  bool quiet = false;
  std::optional<std::array<double, 2>> size;
  std::vector<std::string> layers;
  Flags table() {
    Flags f("usage: prog WORD [options]\n\n", "tail\n");
    f.section("files");
    f.add("-o, --output", "FILE", "where it goes", tools::text(file));
    f.on("--quiet", "print nothing", quiet);
    f.section("numbers");
    f.add("--mm", "MM",
          "a length that is rather long to describe, so long that its help wraps "
          "onto the next line beside the flags",
          tools::number(mm, 0, 5, "a length in [0, 5] mm", 1e-3));
    f.add("--n", "auto|N", "a count", tools::word_or_integer(n, "auto", -1, 0, 9));
    f.add("--size", "WxH", "a size", tools::pair(size, 'x', "WxH"));
    f.add("--layers", "A,B", "some layers", tools::list(layers, "a list"));
    f.add("--strict", "X", "a flag with its own message",
          [](std::string_view) -> Result<> { return fail("--strict: never"); });
    return f;
  }
  Result<> parse(std::vector<std::string_view> args, bool* help_out = nullptr) {
    bool help = false;
    Result<> r = table().parse(args, help, tools::one(word, "word"));
    if (help_out) *help_out = help;
    return r;
  }
};

TEST(Flags, ValuesSwitchesAliasesAndAPositional) {
  CHECK_TRUE(parse({"w", "-o", "a.yaml", "--quiet", "--mm", "2.5", "--n", "auto", "--size",
                    "150X100", "--layers", "x,y"}));
  STRCMP_EQUAL("w", word.c_str());
  STRCMP_EQUAL("a.yaml", file.c_str());
  CHECK_TRUE(quiet);
  DOUBLES_EQUAL(0.0025, mm, 1e-15);
  LONGS_EQUAL(-1, n);
  CHECK_TRUE(size && (*size)[0] == 150 && (*size)[1] == 100);
  LONGS_EQUAL(2, layers.size());
  CHECK_TRUE(parse({"--output", "b", "--n", "7"}));
  STRCMP_EQUAL("b", file.c_str());
  LONGS_EQUAL(7, n);
}

TEST(Flags, EachErrorIsOneLineNamingTheFlagAndTheValue) {
  const std::pair<std::vector<std::string_view>, const char*> cases[] = {
      {{"--mm", "6"}, "--mm: '6' is not a length in [0, 5] mm"},
      {{"--mm", "nan"}, "--mm: 'nan' is not a length in [0, 5] mm"},
      {{"--mm", "1mm"}, "--mm: '1mm' is not a length in [0, 5] mm"},
      {{"--n", "10"}, "--n: '10' is not auto or an integer in [0, 9]"},
      {{"-o", ""}, "-o: '' is not a file name"},
      {{"--size", "150"}, "--size: '150' is not WxH"},
      {{"--layers", "a,,b"}, "--layers: 'a,,b' is not a list"},
      {{"--strict", "x"}, "--strict: never"},
      {{"--mm"}, "--mm needs a value"},
      {{"--frobnicate"}, "unknown option --frobnicate (see --help)"},
      {{"a", "b"}, "one word only (got 'a' and 'b')"},
  };
  for (const auto& [args, says] : cases) {
    word.clear();
    const Result<> r = parse(args);
    CHECK_FALSE(r.ok());
    STRCMP_EQUAL(says, r.error().c_str());
  }
  // A bad value leaves its target as it was.
  mm = 1;
  CHECK_FALSE(parse({"--mm", "-1"}));
  DOUBLES_EQUAL(1, mm, 0);
}

TEST(Flags, HelpComesFromTheTableAndStopsTheParse) {
  bool help = false;
  CHECK_TRUE(parse({"--mm", "1", "--help", "--frobnicate"}, &help));
  CHECK_TRUE(help);
  const std::string h = table().help();
  STRCMP_CONTAINS("usage: prog WORD [options]\n\nfiles\n  -o, --output FILE        where it goes\n",
                  h.c_str());
  STRCMP_CONTAINS("numbers\n  --mm MM", h.c_str());
  for (const char* flag : {"--quiet", "--n auto|N", "--size WxH", "--layers A,B", "--strict X"})
    STRCMP_CONTAINS(flag, h.c_str());
  // Wrapped: no line runs past 92 columns, continuation lines start at the help column.
  std::size_t at = 0;
  for (std::size_t nl; (nl = h.find('\n', at)) != std::string::npos; at = nl + 1) {
    CHECK_TRUE(nl - at <= 92);
    if (h.compare(at, 2, "  ") == 0 && h[at + 2] == ' ')
      CHECK_TRUE(h.compare(at, 27, std::string(27, ' ')) == 0);
  }
  CHECK_TRUE(h.ends_with("tail\n"));
}
