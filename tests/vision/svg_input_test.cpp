// SVG input: shapes with known lengths, every path command absolute and relative, transforms
// and viewports, what is skipped, and bad SVG named by file and line (or line and column).
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <string>

#include "sketchbot/vision/svg_input.hpp"

using namespace sketchbot::vision;

namespace {

constexpr double kTol = 0.05;  // user units

std::string doc(
    const std::string& body,
    const std::string& root_attrs = "width=\"100mm\" height=\"100mm\" viewBox=\"0 0 100 100\"") {
  return "<?xml version=\"1.0\"?>\n<svg xmlns=\"http://www.w3.org/2000/svg\" "
         "xmlns:inkscape=\"http://www.inkscape.org/namespaces/inkscape\" " +
         root_attrs + ">\n" + body + "\n</svg>\n";
}

sketchbot::Result<SvgDrawing> read_doc(const std::string& text,
                                       std::vector<std::string> layers = {}) {
  SvgOptions o;
  o.tolerance = [](const SvgPage&) { return kTol; };
  o.layers = std::move(layers);
  return read_svg(text, "t.svg", o);
}

SvgDrawing ok_read(const std::string& text) {
  auto d = read_doc(text);
  if (!d) FAIL(d.error().c_str());
  return std::move(*d);
}

double length_of(const SvgDrawing& d) {
  double s = 0;
  for (const auto& l : d.lines) s += l.length();
  return s;
}

// Farthest distance of any point from the circle (c, r).
double off_circle(const SvgDrawing& d, cv::Point2d c, double r) {
  double worst = 0;
  for (const auto& l : d.lines)
    for (const auto& p : l.points) worst = std::max(worst, std::abs(cv::norm(p - c) - r));
  return worst;
}

void same_points(const SvgDrawing& a, const SvgDrawing& b) {
  LONGS_EQUAL(a.lines.size(), b.lines.size());
  for (std::size_t k = 0; k < a.lines.size(); ++k) {
    LONGS_EQUAL(a.lines[k].points.size(), b.lines[k].points.size());
    for (std::size_t i = 0; i < a.lines[k].points.size(); ++i)
      CHECK_TRUE(cv::norm(a.lines[k].points[i] - b.lines[k].points[i]) < 1e-9);
  }
}

}  // namespace

TEST_GROUP(SvgInput){};

TEST(SvgInput, ShapesHaveTheirLengths) {
  // A rect's perimeter exactly; a circle's within the flattening tolerance (the polygon is
  // inscribed: never longer, and no point off the circle); a line and a polyline exactly.
  const auto rect = ok_read(doc("<rect x=\"10\" y=\"20\" width=\"30\" height=\"15\"/>"));
  DOUBLES_EQUAL(90, length_of(rect), 1e-12);
  CHECK_TRUE(rect.lines[0].closed);
  const auto circle = ok_read(doc("<circle cx=\"50\" cy=\"50\" r=\"20\"/>"));
  const double c = 2 * M_PI * 20;
  CHECK_TRUE(length_of(circle) <= c && length_of(circle) >= c - 2 * M_PI * kTol);
  CHECK_TRUE(off_circle(circle, {50, 50}, 20) < 1e-9);  // every vertex on it
  // The chord's middle is the farthest from the circle: within the tolerance.
  const auto& p = circle.lines[0].points;
  CHECK_TRUE(20 - cv::norm(0.5 * (p[0] + p[1]) - cv::Point2d(50, 50)) <= kTol);
  const auto rounded = ok_read(doc("<rect width=\"40\" height=\"20\" rx=\"5\"/>"));
  DOUBLES_EQUAL(2 * (40 + 20) - (8 - 2 * M_PI) * 5, length_of(rounded), 2 * M_PI * kTol);
  const auto ell = ok_read(doc("<ellipse cx=\"50\" cy=\"50\" rx=\"30\" ry=\"10\"/>"));
  const double h = std::pow(20.0 / 40, 2);  // Ramanujan's approximation, far finer than kTol
  DOUBLES_EQUAL(M_PI * 40 * (1 + 3 * h / (10 + std::sqrt(4 - 3 * h))), length_of(ell),
                2 * M_PI * kTol);
  const auto lines =
      ok_read(doc("<line x1=\"0\" y1=\"0\" x2=\"30\" y2=\"40\"/>"
                  "<polyline points=\"0,0 10,0 10,10\"/>"
                  "<polygon points=\"0 0, 3 0, 3 4\"/>"));
  DOUBLES_EQUAL(50 + 20 + 12, length_of(lines), 1e-12);
  LONGS_EQUAL(3, lines.shapes);
}

TEST(SvgInput, EveryPathCommandAbsoluteAndRelative) {
  // The same figure written with absolute and with relative commands.
  const auto abs = ok_read(
      doc("<path d=\"M10 10 L20 10 H30 V20 C30 30 40 30 40 20 S50 10 50 20 Q55 30 60 20 T70 20 "
          "A5 5 0 0 1 80 20 A5 5 0 1 0 90 20 Z\"/>"));
  const auto rel =
      ok_read(doc("<path d=\"m10 10 l10 0 h10 v10 c0 10 10 10 10 0 s10-10 10 0 q5 10 10 0 t10 0 "
                  "a5 5 0 0 1 10 0 a5 5 0 1 0 10 0 z\"/>"));
  same_points(abs, rel);
  CHECK_TRUE(abs.lines[0].closed);
  // Implicit repetition, compact numbers and flags without separators.
  const auto compact = ok_read(doc("<path d=\"M1.5.5L2-3e0 4 5M0 0a1 1 0 0110 0\"/>"));
  LONGS_EQUAL(2, compact.lines.size());
  CHECK_TRUE(compact.lines[0].points[1] == cv::Point2d(2, -3));
  CHECK_TRUE(compact.lines[0].points[2] == cv::Point2d(4, 5));
  // Radii too small for the chord are scaled up: a semicircle of radius 5 from (0,0) to (10,0).
  SvgDrawing arc_only;
  arc_only.lines = {compact.lines[1]};
  CHECK_TRUE(off_circle(arc_only, {5, 0}, 5) < 1e-9);
  DOUBLES_EQUAL(M_PI * 5, compact.lines[1].length(), M_PI * kTol);
  // A cubic: every point within the tolerance of the exact curve (sampled finely).
  const auto cub = ok_read(doc("<path d=\"M0 0 C0 40 40 40 40 0\"/>"));
  for (int k = 0; k <= 200; ++k) {
    const double t = k / 200.0, u = 1 - t;
    const cv::Point2d q(3 * u * t * t * 40 + t * t * t * 40,
                        3 * u * u * t * 40 + 3 * u * t * t * 40);
    double best = 1e9;
    const auto& pts = cub.lines[0].points;
    for (std::size_t i = 1; i < pts.size(); ++i) {
      const cv::Point2d ab = pts[i] - pts[i - 1];
      const double s = std::clamp((q - pts[i - 1]).dot(ab) / ab.dot(ab), 0.0, 1.0);
      best = std::min(best, cv::norm(q - (pts[i - 1] + s * ab)));
    }
    CHECK_TRUE(best <= kTol + 1e-9);
  }
}

TEST(SvgInput, TransformsAndViewportsNest) {
  // translate then rotate 90° about the origin: (x, y) → (10 − y, x).
  const auto t =
      ok_read(doc("<g transform=\"translate(10,0)\"><line x1=\"1\" y1=\"2\" x2=\"3\" "
                  "y2=\"4\" transform=\"rotate(90)\"/></g>"));
  CHECK_TRUE(cv::norm(t.lines[0].points[0] - cv::Point2d(8, 1)) < 1e-12);
  CHECK_TRUE(cv::norm(t.lines[0].points[1] - cv::Point2d(6, 3)) < 1e-12);
  const auto m =
      ok_read(doc("<g transform=\"matrix(2 0 0 3 1 1) skewX(45)\"><line x1=\"0\" "
                  "y1=\"1\" x2=\"1\" y2=\"1\"/></g>"));
  CHECK_TRUE(cv::norm(m.lines[0].points[0] - cv::Point2d(3, 4)) < 1e-12);
  CHECK_TRUE(cv::norm(m.lines[0].points[1] - cv::Point2d(5, 4)) < 1e-12);
  // A scaled circle stays within the tolerance in root units.
  const auto s = ok_read(doc("<g transform=\"scale(10)\"><circle cx=\"5\" cy=\"5\" r=\"4\"/></g>"));
  const auto& p = s.lines[0].points;
  CHECK_TRUE(40 - cv::norm(0.5 * (p[0] + p[1]) - cv::Point2d(50, 50)) <= kTol);
  // A nested svg viewport: viewBox 0 0 10 10 shown at 50 × 50 at (20, 20).
  const auto v =
      ok_read(doc("<svg x=\"20\" y=\"20\" width=\"50\" height=\"50\" viewBox=\"0 0 10 "
                  "10\"><line x1=\"0\" y1=\"0\" x2=\"10\" y2=\"10\"/></svg>"));
  CHECK_TRUE(cv::norm(v.lines[0].points[1] - cv::Point2d(70, 70)) < 1e-12);
  // The root's units: 200 mm over a 100-unit viewBox is 2 mm per unit; no viewBox, CSS px.
  DOUBLES_EQUAL(
      2,
      ok_read(doc("<line x2=\"1\"/>", "width=\"200mm\" height=\"10cm\" viewBox=\"0 0 100 50\""))
          .page.mm_per_unit,
      1e-12);
  const auto px = ok_read(doc("<line x2=\"1\"/>", "width=\"96\" height=\"48\""));
  DOUBLES_EQUAL(25.4 / 96, px.page.mm_per_unit, 1e-12);
  DOUBLES_EQUAL(96, px.page.w, 1e-12);
}

TEST(SvgInput, HiddenThingsAndOtherLayersAreSkipped) {
  const std::string two =
      doc("<g id=\"l1\" inkscape:label=\"Pen 1\"><line x2=\"10\"/></g>"
          "<g id=\"l2\" inkscape:groupmode=\"layer\" style=\"display:none\"><line x2=\"20\"/></g>"
          "<g id=\"l3\"><line x2=\"30\" visibility=\"hidden\"/><line x2=\"40\"/>"
          "<defs><line x2=\"50\"/></defs><text>hi</text><use href=\"#x\"/></g>");
  const auto all = ok_read(two);
  DOUBLES_EQUAL(10 + 40, length_of(all), 1e-12);
  bool hidden_note = false, text_note = false, use_note = false;
  for (const auto& n : all.notes) {
    hidden_note = hidden_note || n.find("1 hidden layer") != std::string::npos;
    text_note = text_note || n.find("text is skipped") != std::string::npos;
    use_note = use_note || n.find("use references") != std::string::npos;
  }
  CHECK_TRUE(hidden_note && text_note && use_note);
  auto one = read_doc(two, {"Pen 1"});
  CHECK_TRUE(one.ok());
  DOUBLES_EQUAL(10, length_of(*one), 1e-12);
  auto by_id = read_doc(two, {"l3"});
  DOUBLES_EQUAL(40, length_of(*by_id), 1e-12);
  auto none = read_doc(two, {"Pen 9"});
  CHECK_FALSE(none.ok());
  STRCMP_CONTAINS("no layer \"Pen 9\"", none.error().c_str());
}

TEST(SvgInput, BadSvgIsNamedByFileAndLine) {
  struct Case {
    std::string text;
    const char* says;
  };
  const std::vector<Case> cases = {
      {"<svg width=\"10\" height=\"10\">\n<line x2=\"1\">\n</svg>", "t.svg:3:"},  // mismatched tag
      {"not xml at all", "t.svg:1:"},
      {doc("<path id=\"p1\" d=\"M0 0 L10\"/>"),
       "t.svg:3: <path id=\"p1\">: bad path data at character 9: a number is missing"},
      {doc("<path d=\"L10 10\"/>"), "must begin with a moveto"},
      {doc("<path d=\"M0 0 X5 5\"/>"), "an unknown command"},
      {doc("<path d=\"M0 0 A5 5 0 2 0 10 0\"/>"), "an arc flag must be 0 or 1"},
      {doc("<g transform=\"spin(3)\"><line x2=\"1\"/></g>"), "is not a transform list"},
      {doc("<circle r=\"-1\"/>"), "a negative radius"},
      {doc("<rect width=\"5%\" height=\"5\"/>"), "is not a length in user units"},
      {doc("<polyline points=\"1 2 3\"/>"), "odd count"},
      {"<?xml version=\"1.0\"?><html/>", "not <svg>"},
      {doc("<line x2=\"1\"/>", ""), "the page has no size"},
      {doc("<text>only text</text>"), "nothing to draw"},
  };
  for (const Case& c : cases) {
    const auto d = read_doc(c.text);
    if (d.ok() || d.error().find(c.says) == std::string::npos)
      FAIL((std::string("expected '") + c.says + "', got '" + (d.ok() ? "ok" : d.error()) + "'")
               .c_str());
  }
  CHECK_TRUE(looks_like_svg(std::string_view("\xEF\xBB\xBF  <?xml version=\"1.0\"?><svg/>")));
  CHECK_FALSE(looks_like_svg(std::string_view("\x89PNG\r\n")));
}

TEST(SvgInput, LayersAndColoursArePensInTheirNumberedOrder) {
  // Inkscape layers: "2 red" after "1 outline" by their numbers, though it comes first; a
  // hidden layer and a % layer draw nothing; a black path outside the layers joins
  // "1 outline"; a blue one outside them is a pen of its own, after the layers.
  const SvgDrawing d = ok_read(
      doc("<g inkscape:groupmode=\"layer\" inkscape:label=\"2 red\" style=\"stroke:#ff0000\">"
          "<line x1=\"0\" y1=\"50\" x2=\"90\" y2=\"50\"/></g>"
          "<g inkscape:groupmode=\"layer\" inkscape:label=\"1 outline\" stroke=\"black\">"
          "<rect x=\"5\" y=\"5\" width=\"80\" height=\"80\" fill=\"none\"/></g>"
          "<g inkscape:groupmode=\"layer\" inkscape:label=\"3 hidden\" style=\"display:none\">"
          "<line x1=\"0\" y1=\"0\" x2=\"9\" y2=\"9\" stroke=\"green\"/></g>"
          "<g inkscape:groupmode=\"layer\" inkscape:label=\"%notes\">"
          "<line x1=\"0\" y1=\"0\" x2=\"9\" y2=\"9\" stroke=\"green\"/></g>"
          "<path d=\"M10 10 L20 20\" stroke=\"#000\"/>"
          "<path d=\"M30 10 L40 20\" stroke=\"rgb(0, 0, 255)\"/>"));
  LONGS_EQUAL(3, d.pens.size());
  STRCMP_EQUAL("1 outline", d.pens[0].name.c_str());
  STRCMP_EQUAL("#000000", d.pens[0].colour.c_str());
  STRCMP_EQUAL("2 red", d.pens[1].name.c_str());
  STRCMP_EQUAL("#ff0000", d.pens[1].colour.c_str());
  STRCMP_EQUAL("#0000ff", d.pens[2].name.c_str());
  LONGS_EQUAL(4, d.lines.size());
  LONGS_EQUAL(4, d.line_pen.size());
  LONGS_EQUAL(1, d.line_pen[0]);  // the red line
  LONGS_EQUAL(0, d.line_pen[1]);  // the outline
  LONGS_EQUAL(0, d.line_pen[2]);  // black, outside the layers
  LONGS_EQUAL(2, d.line_pen[3]);  // blue
  // Without layers: one pen per colour in order of first use; one colour is one pen (none
  // listed), and so are two layers in the same colour.
  const SvgDrawing c =
      ok_read(doc("<g stroke=\"blue\"><path d=\"M0 0 L9 9\"/></g>"
                  "<path d=\"M0 9 L9 0\" stroke=\"#f00\"/>"
                  "<path d=\"M5 0 L5 9\" style=\"stroke: blue\"/>"));
  LONGS_EQUAL(2, c.pens.size());
  STRCMP_EQUAL("#0000ff", c.pens[0].colour.c_str());
  LONGS_EQUAL(0, c.line_pen[2]);
  CHECK(ok_read(doc("<path d=\"M0 0 L9 9\" stroke=\"red\"/><path d=\"M0 9 L9 0\" stroke=\"red\"/>"))
            .pens.empty());
  CHECK(ok_read(doc("<g inkscape:groupmode=\"layer\" inkscape:label=\"a\" stroke=\"#000\">"
                    "<path d=\"M0 0 L9 9\"/></g>"
                    "<g inkscape:groupmode=\"layer\" inkscape:label=\"b\" stroke=\"#000\">"
                    "<path d=\"M0 9 L9 0\"/></g>"))
            .pens.empty());
}
