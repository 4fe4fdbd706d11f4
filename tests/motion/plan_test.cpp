// Stroke plans: reading, every kind of bad plan, and the writer's round trip.
#include <CppUTest/TestHarness.h>

#include <string>

#include "sketchbot/motion/plan.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;

namespace {
const char* kGood =
    "version: 1\n"
    "units: m\n"
    "frame: table\n"
    "source: {image: cat.png, width_px: 300, height_px: 200}\n"
    "region_m: {x: [0, 0.15], y: [0, 0.1]}\n"
    "strokes:\n"
    "  - points: [[0.01, 0.02], [0.03, 0.04]]\n"
    "  - closed: true\n"
    "    points: [[0.05, 0.05], [0.06, 0.05], [0.05, 0.06], [0.05, 0.05]]\n";

std::string first_error(const std::string& text) {
  config::Diagnostics d("p.yaml");
  if (parse_plan(text, d)) return "(parsed)";
  return d.format(d.errors().front());
}

std::string with(std::string text, const std::string& from, const std::string& to) {
  text.replace(text.find(from), from.size(), to);
  return text;
}
}  // namespace

TEST_GROUP(Plan){};

TEST(Plan, ReadsStrokesSourceAndRegion) {
  config::Diagnostics d("p.yaml");
  auto p = parse_plan(kGood, d);
  if (!p) FAIL(d.format_all().c_str());
  LONGS_EQUAL(2, p->strokes.size());
  LONGS_EQUAL(6, p->point_count());
  DOUBLES_EQUAL(0.04, p->strokes[0].points_m[1][1], 0);
  CHECK(p->strokes[1].closed);
  LONGS_EQUAL(8, p->strokes[1].mark.line);
  STRCMP_EQUAL("cat.png", p->source.image.c_str());
  LONGS_EQUAL(200, p->source.height_px);
  DOUBLES_EQUAL(0.15, (*p->region_m)[1], 0);
}

TEST(Plan, BadPlansNameFileLineAndColumn) {
  STRCMP_EQUAL("p.yaml:1:10: version: unsupported plan version 2 (this build reads 1)",
               first_error(with(kGood, "version: 1", "version: 2")).c_str());
  STRCMP_EQUAL("p.yaml:2:8: units: expected 'm' (plans are in metres), got 'mm'",
               first_error(with(kGood, "units: m", "units: mm")).c_str());
  STRCMP_EQUAL("p.yaml:3:8: frame: expected 'table' (plans are in the table frame), got 'robot'",
               first_error(with(kGood, "frame: table", "frame: robot")).c_str());
  STRCMP_EQUAL("p.yaml:7:13: strokes[0].points: a stroke needs at least 2 points, got 1",
               first_error(with(kGood, "[[0.01, 0.02], [0.03, 0.04]]", "[[0.01, 0.02]]")).c_str());
  STRCMP_EQUAL("p.yaml:7:35: strokes[0].points[1][1]: expected a number, got 'y'",
               first_error(with(kGood, "[0.03, 0.04]", "[0.03, y]")).c_str());
  STRCMP_EQUAL("p.yaml:7:28: strokes[0].points[1]: expected a list of 2 numbers, got a list of 3",
               first_error(with(kGood, "[0.03, 0.04]", "[0.03, 0.04, 0]")).c_str());
  STRCMP_EQUAL(
      "p.yaml:7:28: strokes[0].points[1]: a point more than 10 m from the table origin "
      "is not on a table",
      first_error(with(kGood, "[0.03, 0.04]", "[30, 0.04]")).c_str());
  {
    config::Diagnostics d("p.yaml");
    CHECK(!parse_plan(with(kGood, "  - points: [[0.01", "  - pointz: [[0.01"), d));
    STRCMP_CONTAINS("p.yaml:7:5: strokes[0]: missing required key 'points'",
                    d.format_all().c_str());
    STRCMP_CONTAINS(
        "p.yaml:7:5: strokes[0]: unknown key 'pointz' (known keys: closed, pen, points)",
        d.format_all().c_str());
  }
  STRCMP_EQUAL("p.yaml:6:10: strokes: the plan has no strokes",
               first_error("version: 1\nunits: m\nframe: table\nsource: {}\nregion_m: {x: [0, 1], "
                           "y: [0, 1]}\nstrokes: []\n")
                   .c_str());
}

TEST(Plan, AFramedPlansCropIsReadBackAndMustLieInTheImage) {
  const std::string framed =
      with(kGood, "height_px: 200}", "height_px: 200, crop_px: [20, 10, 150, 100]}");
  config::Diagnostics d("p.yaml");
  auto p = parse_plan(framed, d);
  if (!p) FAIL(d.format_all().c_str());
  CHECK(p->source.crop_px.has_value());
  LONGS_EQUAL(150, (*p->source.crop_px)[2]);
  config::Diagnostics d2("q.yaml");
  auto q = parse_plan(plan_to_yaml(*p), d2);
  CHECK(q && q->source.crop_px == p->source.crop_px);
  // Absent: the whole image; and a plan without it is written without it.
  config::Diagnostics d3("r.yaml");
  auto whole = parse_plan(kGood, d3);
  CHECK_FALSE(whole->source.crop_px.has_value());
  CHECK(plan_to_yaml(*whole).find("crop_px") == std::string::npos);
  STRCMP_EQUAL("p.yaml:4:66: source.crop_px: the crop reaches outside the 300x200 px image",
               first_error(with(framed, "[20, 10, 150, 100]", "[200, 10, 150, 100]")).c_str());
  STRCMP_EQUAL("p.yaml:4:75: source.crop_px[2]: 0 is out of range [1, 1048576]",
               first_error(with(framed, "[20, 10, 150, 100]", "[20, 10, 0, 100]")).c_str());
}

TEST(Plan, PensAreListedAndEachStrokeNamesOne) {
  const std::string two = with(with(kGood, "strokes:\n",
                                    "pens:\n  - {name: 1 outline, colour: black}\n"
                                    "  - {name: 2 red, colour: '#f00'}\nstrokes:\n"),
                               "  - closed: true\n", "  - closed: true\n    pen: 2\n");
  config::Diagnostics d("p.yaml");
  auto p = parse_plan(two, d);
  if (!p) FAIL(d.format_all().c_str());
  LONGS_EQUAL(2, p->pens.size());
  STRCMP_EQUAL("2 red", p->pens[1].name.c_str());
  LONGS_EQUAL(0, p->strokes[0].pen);  // no pen: the first
  LONGS_EQUAL(1, p->strokes[1].pen);
  LONGS_EQUAL(1, p->pen_changes());
  STRCMP_EQUAL("pen 2 (2 red, #f00)", p->pen_label(1).c_str());
  // The writer names every stroke's pen, and reads back the same.
  const std::string text = plan_to_yaml(*p);
  STRCMP_CONTAINS("  - pen: 2\n    closed: true\n", text.c_str());
  config::Diagnostics d2("q.yaml");
  auto q = parse_plan(text, d2);
  if (!q) FAIL((d2.format_all() + text).c_str());
  LONGS_EQUAL(2, q->pens.size());
  STRCMP_EQUAL("#f00", q->pens[1].colour.c_str());
  LONGS_EQUAL(1, q->strokes[1].pen);
  // A version 1 plan without pens is one pen, written as before.
  config::Diagnostics d3("r.yaml");
  auto one = parse_plan(kGood, d3);
  CHECK(one->pens.empty());
  LONGS_EQUAL(0, one->pen_changes());
  CHECK(plan_to_yaml(*one).find("pen") == std::string::npos);
  // Bad pens.
  STRCMP_EQUAL("p.yaml:12:10: strokes[1].pen: 3 is out of range [1, 2]",
               first_error(with(two, "pen: 2", "pen: 3")).c_str());
  STRCMP_EQUAL(
      "p.yaml:8:27: pens[1].colour: 'redd' is not a colour (#rrggbb, #rgb, rgb(r, g, b) or a CSS "
      "basic name)",
      first_error(with(two, "'#f00'", "redd")).c_str());
  STRCMP_EQUAL(
      "p.yaml:9:10: strokes[1].pen: a stroke names a pen, but the plan lists no pens",
      first_error(with(kGood, "  - closed: true\n", "  - closed: true\n    pen: 1\n")).c_str());
}

TEST(Plan, ColoursAreReadAsCssWrites) {
  auto rgb = [](const char* s) {
    const auto c = parse_colour(s);
    return c ? colour_hex(*c) : std::string("none");
  };
  STRCMP_EQUAL("#ff0000", rgb("#f00").c_str());
  STRCMP_EQUAL("#12abef", rgb("#12ABef").c_str());
  STRCMP_EQUAL("#0a141e", rgb("rgb(10, 20, 30)").c_str());
  STRCMP_EQUAL("#808080", rgb("Grey").c_str());
  STRCMP_EQUAL("#000000", rgb(" black ").c_str());
  STRCMP_EQUAL("none", rgb("#12345").c_str());
  STRCMP_EQUAL("none", rgb("rgb(300, 0, 0)").c_str());
  STRCMP_EQUAL("none", rgb("reddish").c_str());
}

TEST(Plan, MissingAndUnreadableFiles) {
  config::Diagnostics d("/nonexistent/plan.yaml");
  CHECK(!load_plan("/nonexistent/plan.yaml", d));
  STRCMP_EQUAL("/nonexistent/plan.yaml: cannot open: No such file or directory\n",
               d.format_all().c_str());
}

TEST(Plan, TheWriterRoundTrips) {
  config::Diagnostics d("p.yaml");
  auto p = parse_plan(kGood, d);
  const std::string text = plan_to_yaml(*p);
  config::Diagnostics d2("q.yaml");
  auto q = parse_plan(text, d2);
  if (!q) FAIL((d2.format_all() + text).c_str());
  LONGS_EQUAL(p->strokes.size(), q->strokes.size());
  for (std::size_t i = 0; i < p->strokes.size(); ++i) {
    CHECK(p->strokes[i].closed == q->strokes[i].closed);
    for (std::size_t k = 0; k < p->strokes[i].points_m.size(); ++k) {
      DOUBLES_EQUAL(p->strokes[i].points_m[k][0], q->strokes[i].points_m[k][0], 1e-9);
      DOUBLES_EQUAL(p->strokes[i].points_m[k][1], q->strokes[i].points_m[k][1], 1e-9);
    }
  }
  STRCMP_EQUAL("cat.png", q->source.image.c_str());
  DOUBLES_EQUAL(0.1, (*q->region_m)[3], 1e-12);
}
