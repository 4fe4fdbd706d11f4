// Ink mode and the automatic rule: thick lines drawn once along their middle, the skeleton
// covered, no side-by-side passes, and the rule's choice on drawn pictures and the examples.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/ink.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "support/process.hpp"

using namespace sketchbot::vision;

namespace {

cv::Mat paper(int w = 300, int h = 300) {
  return cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
}

Prepared prep(const cv::Mat& img, TraceMode mode) {
  PrepareOptions o;
  o.mode = mode;
  auto p = prepare(img, o);
  if (!p) FAIL(p.error().c_str());
  return std::move(*p);
}

cv::Mat example(const char* name) {
  auto img = load_grayscale(sketchbot::test::source(std::string("examples/images/") + name), 300);
  if (!img) FAIL(img.error().c_str());
  return img->gray;
}

// Distance from p to the segment ab.
double to_segment(cv::Point2d p, cv::Point2d a, cv::Point2d b) {
  const cv::Point2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.dot(ab), 0.0, 1.0);
  return cv::norm(p - (a + t * ab));
}

// A stroke point back in image pixels.
cv::Point2d in_image(const Prepared& p, const cv::Point2d& q) {
  return {(q.x - p.map.x0) / p.map.sx, (q.y - p.map.y0) / p.map.sy};
}

}  // namespace

TEST_GROUP(Ink){};

TEST(Ink, AThickLineIsDrawnOnceAlongItsMiddle) {
  // 9 px wide, from (40, 60) to (260, 220), in pixel centres; rounded caps.
  cv::Mat m = paper();
  const cv::Point2d a(40.5, 60.5), b(260.5, 220.5);
  cv::line(m, {40, 60}, {260, 220}, cv::Scalar(0), 9, cv::LINE_AA);
  const Prepared p = prep(m, TraceMode::ink);
  LONGS_EQUAL(1, p.strokes.size());
  // Every point within a pixel of the line's middle, caps included (the skeleton runs into
  // them, at most their radius further).
  const cv::Point2d u = (b - a) / cv::norm(b - a);
  double worst = 0;
  for (const cv::Point2d& q : p.strokes[0].points)
    worst = std::max(worst, to_segment(in_image(p, q), a - 4.5 * u, b + 4.5 * u));
  if (worst > 1.0) FAIL(("a point is " + std::to_string(worst) + " px off the middle").c_str());
  // Its length: the line's, less up to the line's width at the ends (the skeleton stops inside
  // the caps), never the doubled outline.
  const double len_px = total_length(p.strokes) / p.map.scale_x();
  const double true_px = cv::norm(b - a);
  CHECK_TRUE(len_px >= true_px - 4 && len_px <= true_px + 9);
  DOUBLES_EQUAL(10, p.ink_width_px, 1.5);  // antialiased: about a pixel wider at the threshold
  // The edge mode draws both sides.
  const Prepared e = prep(m, TraceMode::centerline);
  CHECK_TRUE(total_length(e.strokes) / p.map.scale_x() >= 1.8 * true_px);
}

TEST(Ink, ACrossAndARingKeepTheirShape) {
  cv::Mat m = paper();
  cv::line(m, {50, 150}, {250, 150}, cv::Scalar(0), 6);
  cv::line(m, {150, 50}, {150, 250}, cv::Scalar(0), 6);
  cv::circle(m, {150, 150}, 70, cv::Scalar(0), 5, cv::LINE_AA);
  const Prepared p = prep(m, TraceMode::ink);
  // Four arms and four arcs meet in five crossings: the skeleton's length is the lines'
  // (400 px of arms, 2π·70 of ring), not their outlines'. Thinning splits a crossing of thick
  // lines into two junctions a line width apart, which adds up to about that per crossing.
  const double len_px = p.edge_length_m / p.map.scale_x();
  const double want = 400 + 2 * M_PI * 70;
  if (!(len_px >= want - 10 && len_px <= want + 5 * 6))
    FAIL(("length " + std::to_string(len_px) + " px, the lines' " + std::to_string(want)).c_str());
  // Every stroke point within 1.5 px of a line's middle, but near the crossings, where the
  // junctions lie up to half a line's width off: no spur, no outline.
  const cv::Point2d crossings[] = {
      {150.5, 150.5}, {80.5, 150.5}, {220.5, 150.5}, {150.5, 80.5}, {150.5, 220.5}};
  for (const Polyline& l : p.strokes)
    for (const cv::Point2d& q : l.points) {
      const cv::Point2d x = in_image(p, q);
      if (std::any_of(std::begin(crossings), std::end(crossings),
                      [&](const cv::Point2d& c) { return cv::norm(x - c) <= 6; }))
        continue;
      const double d = std::min({to_segment(x, {47, 150.5}, {254, 150.5}),  // caps: 3.5 px
                                 to_segment(x, {150.5, 47}, {150.5, 254}),
                                 std::abs(cv::norm(x - cv::Point2d(150.5, 150.5)) - 70)});
      if (d > 1.5)
        FAIL(("a point " + std::to_string(d) + " px off the lines at " + std::to_string(x.x) + "," +
              std::to_string(x.y))
                 .c_str());
    }
  CHECK_TRUE(edge_coverage(p) >= 0.999);
}

TEST(Ink, AutomaticPicksInkForLineArtAndEdgesForAreas) {
  // Lines about 3 px wide; 9 px wide (3 % of the picture) is an area to the rule.
  cv::Mat lines = paper();
  cv::line(lines, {20, 30}, {280, 60}, cv::Scalar(0), 2, cv::LINE_AA);
  cv::ellipse(lines, {150, 180}, {80, 40}, 20, 0, 360, cv::Scalar(0), 2, cv::LINE_AA);
  cv::putText(lines, "NAO", {60, 280}, cv::FONT_HERSHEY_SIMPLEX, 1.6, cv::Scalar(0), 2);
  cv::Mat marker = paper();
  cv::line(marker, {20, 30}, {280, 200}, cv::Scalar(0), 9, cv::LINE_AA);
  cv::Mat filled = paper();
  cv::circle(filled, {90, 90}, 50, cv::Scalar(0), cv::FILLED, cv::LINE_AA);
  cv::rectangle(filled, {170, 40}, {270, 120}, cv::Scalar(60), cv::FILLED);
  cv::Mat faint = paper();
  cv::line(faint, {20, 30}, {280, 60}, cv::Scalar(220), 4);  // contrast 35
  cv::Mat blank = paper();
  struct Case {
    const char* name;
    cv::Mat img;
    TraceMode want;
    const char* why;
  };
  const Case cases[] = {
      {"lines", lines, TraceMode::ink, "line art"},
      {"filled", filled, TraceMode::centerline, "areas wider than"},
      {"marker", marker, TraceMode::centerline, "areas wider than"},
      {"faint", faint, TraceMode::centerline, "faint"},
      {"house.png", example("house.png"), TraceMode::ink, "line art"},
      {"text.png", example("text.png"), TraceMode::ink, "line art"},
      {"horse.png", example("horse.png"), TraceMode::centerline, "ink covers"},
      {"chelsea.jpg", example("chelsea.jpg"), TraceMode::centerline, "areas wider than"},
      {"astronaut.jpg", example("astronaut.jpg"), TraceMode::centerline, "areas wider than"},
  };
  for (const Case& c : cases) {
    const Ink ink = find_ink(c.img, {});
    std::string why;
    const bool art = looks_like_line_art(ink, &why);
    if (art != (c.want == TraceMode::ink) || why.find(c.why) == std::string::npos)
      FAIL((std::string(c.name) + ": " + why).c_str());
    if (c.name != std::string("faint")) {
      const Prepared p = prep(c.img, TraceMode::automatic);
      // Not line art, and a face in it: automatic mode draws a portrait; a photo without one
      // (the cat) its tone. Black areas on white paper are bold line art: ink mode, filled.
      const std::string name = c.name;
      const TraceMode want = name == "astronaut.jpg"                ? TraceMode::portrait
                             : name == "chelsea.jpg"                ? TraceMode::tone
                             : name == "filled" || name == "marker" ? TraceMode::ink
                                                                    : c.want;
      if (p.mode != want) FAIL(c.name);
      // A photo's reason goes on with the face search ("; no face found").
      CHECK_TRUE(p.mode_reason.starts_with(why));
    }
  }
  // No ink at all: the rule says so, and the edges find nothing either.
  std::string why;
  CHECK_FALSE(looks_like_line_art(find_ink(blank, {}), &why));
  STRCMP_CONTAINS("ink covers 0.0 %", why.c_str());
}

TEST(Ink, UnevenPaperIsFlattenedBeforeTheThreshold) {
  // A page lit from one side: paper from 90 to 250, lines 50 darker than the paper under them.
  cv::Mat m(200, 300, CV_8UC1);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c)
      m.at<std::uint8_t>(r, c) = static_cast<std::uint8_t>(90 + c * 160 / 299);
  cv::Mat lines = paper(300, 200);
  cv::line(lines, {20, 50}, {280, 50}, cv::Scalar(0), 3);
  cv::line(lines, {20, 150}, {280, 150}, cv::Scalar(0), 3);
  for (int r = 0; r < m.rows; ++r)
    for (int c = 0; c < m.cols; ++c)
      if (!lines.at<std::uint8_t>(r, c)) m.at<std::uint8_t>(r, c) -= 50;
  // Without flattening, Otsu splits the dark half of the page from the light one.
  InkOptions raw;
  raw.background_px = 0;
  CHECK_TRUE(find_ink(m, raw).ink_fraction > 0.2);
  const Ink flat = find_ink(m, {});
  DOUBLES_EQUAL(cv::countNonZero(lines == 0) / (300.0 * 200), flat.ink_fraction, 0.003);
  const Prepared p = prep(m, TraceMode::ink);
  LONGS_EQUAL(2, p.strokes.size());
}

TEST(Ink, TheExamplesAreDrawnOnceWithTheirSkeletonCovered) {
  for (const char* name : {"house.png", "text.png"}) {
    const cv::Mat img = example(name);
    const Prepared ink = prep(img, TraceMode::ink);
    const Prepared edge = prep(img, TraceMode::centerline);
    // Every pixel of the ink skeleton within 1 px of a pen-down stroke.
    const double cover = edge_coverage(ink, 1);
    if (cover < 0.999) FAIL((std::string(name) + ": coverage " + std::to_string(cover)).c_str());
    // No two passes side by side within the ink's width (plus the pixel either side), where the
    // edge mode's outlines run beside each other for much of their length.
    const double within = std::max(2.0, ink.ink_width_px) + 1.5;
    const double beside_ink = side_by_side_length(ink, within) / total_length(ink.strokes);
    const double beside_edge = side_by_side_length(edge, within) / total_length(edge.strokes);
    if (beside_ink > 0.02 || beside_edge < 0.2)
      FAIL((std::string(name) + ": beside ink " + std::to_string(beside_ink) + ", edge " +
            std::to_string(beside_edge))
               .c_str());
  }
  // The house's pen-down length is about half the edge mode's (docs/sketch-plan.md).
  const cv::Mat house = example("house.png");
  CHECK_TRUE(total_length(prep(house, TraceMode::ink).strokes) <=
             0.55 * total_length(prep(house, TraceMode::centerline).strokes));
}

TEST(Ink, ShortThickDiagonalsKeepTheirLength) {
  // The house's sun rays at 300 px: 3 px wide, about 9 px long, at 45°. Zhang–Suen alone
  // erodes such a line from both tips to a stub; kept tips leave it its length.
  cv::Mat m = paper(100, 100);
  cv::line(m, {20, 20}, {27, 27}, cv::Scalar(0), 3, cv::LINE_AA);
  cv::line(m, {70, 20}, {63, 27}, cv::Scalar(0), 3, cv::LINE_AA);
  cv::line(m, {20, 80}, {80, 80}, cv::Scalar(0), 3, cv::LINE_AA);  // something long beside them
  const Prepared p = prep(m, TraceMode::ink);
  LONGS_EQUAL(3, p.strokes.size());
  for (const Polyline& l : p.strokes) {
    const double px = l.length() / p.map.scale_x();
    if (px < 7) FAIL(("a stroke of " + std::to_string(px) + " px").c_str());
  }
}
