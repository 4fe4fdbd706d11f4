// The whole preparation on pictures the test draws (shapes, lines, text) and on the bundled
// examples: coverage, pen-down length against the edges' true length, order, determinism, map.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <random>

#include "sketchbot/vision/edges.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "support/process.hpp"

using namespace sketchbot::vision;

namespace {

cv::Mat paper(int w = 300, int h = 300) {
  return cv::Mat(h, w, CV_8UC1, cv::Scalar(255));
}

// Shapes with known perimeters (in pixels).
struct Picture {
  cv::Mat img;
  double edge_length_px;
};

Picture shapes() {
  Picture p{paper(), 0};
  cv::circle(p.img, {90, 90}, 50, cv::Scalar(0), cv::FILLED, cv::LINE_AA);
  p.edge_length_px += 2 * M_PI * 50;
  cv::rectangle(p.img, {170, 40}, {270, 120}, cv::Scalar(60), cv::FILLED);
  p.edge_length_px += 2 * (100 + 80);
  std::vector<cv::Point> tri = {{40, 270}, {140, 270}, {90, 180}};
  cv::fillConvexPoly(p.img, tri, cv::Scalar(30), cv::LINE_AA);
  p.edge_length_px += 100 + 2 * std::hypot(50, 90);
  std::vector<cv::Point> hex;
  for (int k = 0; k < 6; ++k)
    hex.emplace_back(220 + static_cast<int>(std::lround(45 * std::cos(k * M_PI / 3))),
                     225 + static_cast<int>(std::lround(45 * std::sin(k * M_PI / 3))));
  cv::fillConvexPoly(p.img, hex, cv::Scalar(0), cv::LINE_AA);
  for (int k = 0; k < 6; ++k)
    p.edge_length_px +=
        cv::norm(hex[static_cast<std::size_t>(k)] - hex[static_cast<std::size_t>((k + 1) % 6)]);
  return p;
}

cv::Mat lines() {
  cv::Mat m = paper();
  cv::line(m, {20, 30}, {280, 60}, cv::Scalar(0), 4, cv::LINE_AA);
  cv::line(m, {40, 280}, {260, 100}, cv::Scalar(0), 4, cv::LINE_AA);
  cv::line(m, {150, 80}, {150, 280}, cv::Scalar(0), 4, cv::LINE_AA);
  cv::ellipse(m, {150, 180}, {80, 40}, 20, 0, 360, cv::Scalar(0), 3, cv::LINE_AA);
  return m;
}

cv::Mat text() {
  cv::Mat m = paper(300, 120);
  cv::putText(m, "Sketch", {10, 50}, cv::FONT_HERSHEY_SIMPLEX, 1.6, cv::Scalar(0), 3, cv::LINE_AA);
  cv::putText(m, "NAO 2015", {10, 105}, cv::FONT_HERSHEY_COMPLEX, 1.3, cv::Scalar(0), 2,
              cv::LINE_AA);
  return m;
}

Prepared prep(const cv::Mat& img, PrepareOptions o = {}) {
  auto p = prepare(img, o);
  if (!p) FAIL(p.error().c_str());
  return std::move(*p);
}

double pen_down(const Prepared& p) {
  return total_length(p.strokes);
}

}  // namespace

TEST_GROUP(Edges){};

TEST(Edges, AutomaticThresholdsFindAStepAndIgnoreFaintNoise) {
  cv::Mat m(100, 100, CV_8UC1, cv::Scalar(200));
  m(cv::Rect(50, 0, 50, 100)).setTo(60);
  cv::Mat noise(m.size(), CV_16SC1);
  cv::randn(noise, 0, 2);
  cv::Mat noisy;
  m.convertTo(noisy, CV_16SC1);
  noisy += noise;
  noisy.convertTo(m, CV_8UC1);
  const Edges e = detect_edges(m, {});
  CHECK_TRUE(e.high >= EdgeOptions{}.auto_min_high);
  DOUBLES_EQUAL(0.4 * e.high, e.low, 1e-9);
  // One line of about 100 px along the step, nothing elsewhere.
  CHECK_TRUE(e.pixels >= 95 && e.pixels <= 130);
  for (int y = 0; y < m.rows; ++y)
    for (int x = 0; x < m.cols; ++x)
      if (e.mask.at<unsigned char>(y, x)) CHECK_TRUE(std::abs(x - 49.5) <= 1.5);
}

TEST(Edges, GivenThresholdsAreUsedAndBadOptionsRefused) {
  EdgeOptions o;
  o.low = 20;
  o.high = 50;
  const Edges e = detect_edges(shapes().img, o);
  DOUBLES_EQUAL(20, e.low, 0);
  DOUBLES_EQUAL(50, e.high, 0);
  CHECK_TRUE(check(o).ok());
  o.low = 60;
  CHECK_FALSE(check(o).ok());
  o = {};
  o.low = 10;
  CHECK_FALSE(check(o).ok());  // one threshold without the other
  o = {};
  o.blur_sigma_px = -1;
  CHECK_FALSE(check(o).ok());
}

TEST_GROUP(Prepare){};

TEST(Prepare, ShapesAreCoveredAndDrawnOnceAlongTheirPerimeter) {
  const Picture pic = shapes();
  PrepareOptions e;
  e.mode = TraceMode::centerline;  // by their edges (automatic mode fills the black ones)
  const Prepared p = prep(pic.img, e);
  const double scale = p.map.scale_x();  // metres per pixel
  const double truth = pic.edge_length_px * scale;
  CHECK_TRUE(edge_coverage(p) >= 0.99);
  CHECK_TRUE(pen_down(p) <= 1.1 * truth);
  CHECK_TRUE(pen_down(p) >= 0.9 * truth);
  // Four closed outlines, each one stroke.
  LONGS_EQUAL(4, p.strokes.size());
  // The paper's method draws them about twice.
  PrepareOptions b;
  b.mode = TraceMode::border;
  b.order = OrderMethod::none;
  const Prepared q = prep(pic.img, b);
  CHECK_TRUE(pen_down(q) >= 1.7 * truth);
  CHECK_TRUE(edge_coverage(q) >= 0.99);
}

TEST(Prepare, LinesAndTextAreCoveredWithinTenPercentOfTheEdgeLength) {
  for (const cv::Mat& img : {lines(), text()}) {
    // By their edges: both are drawn in 9 px strokes, which automatic mode now fills.
    PrepareOptions e;
    e.mode = TraceMode::centerline;
    const Prepared p = prep(img, e);
    CHECK_TRUE(edge_coverage(p) >= 0.99);
    CHECK_TRUE(pen_down(p) <= 1.1 * p.edge_length_m);
    // The skeleton length itself is the edge pixels' chain length: never more than √2 per pixel.
    CHECK_TRUE(p.edge_length_m <= std::sqrt(2.0) * p.edges.pixels * p.map.scale_x());
    PrepareOptions b;
    b.mode = TraceMode::border;
    const Prepared q = prep(img, b);
    CHECK_TRUE(pen_down(q) >= 1.6 * p.edge_length_m);
  }
}

TEST(Prepare, OrderCutsTravelAgainstTheTracedOrderAndPlainGreedy) {
  const cv::Mat img = text();
  PrepareOptions o;
  o.mode = TraceMode::centerline;  // its edges (automatic mode fills the bold letters)
  const Prepared full = prep(img, o);
  o.order = OrderMethod::greedy;
  o.seams = false;
  const Prepared plain = prep(img, o);
  o.order = OrderMethod::none;
  const Prepared none = prep(img, o);
  CHECK_TRUE(full.order.travel_final < 0.5 * none.order.travel_final);
  CHECK_TRUE(full.order.travel_final < plain.order.travel_final);
  DOUBLES_EQUAL(none.order.travel_given, full.order.travel_given, 1e-12);
}

TEST(Prepare, RepeatedRunsGiveIdenticalStrokes) {
  const cv::Mat img = lines();
  const Prepared a = prep(img), b = prep(img);
  LONGS_EQUAL(a.strokes.size(), b.strokes.size());
  for (std::size_t i = 0; i < a.strokes.size(); ++i) {
    CHECK_TRUE(a.strokes[i].points == b.strokes[i].points);
    CHECK_EQUAL(a.strokes[i].closed, b.strokes[i].closed);
  }
}

TEST(Prepare, TheMapKeepsTheAspectInsideTheRegion) {
  PrepareOptions o;
  o.region = {0.02, 0.14, 0.01, 0.09};  // 120 x 80 mm
  const Prepared p = prep(text(), o);   // 300 x 120 px: the width fills the region
  DOUBLES_EQUAL(p.map.scale_x(), p.map.scale_y(), 1e-15);
  DOUBLES_EQUAL(0.12 / 300, p.map.scale_x(), 1e-15);
  for (const auto& s : p.strokes)
    for (const auto& q : s.points) {
      CHECK_TRUE(q.x >= 0.02 - 1e-12 && q.x <= 0.14 + 1e-12);
      CHECK_TRUE(q.y >= 0.01 - 1e-12 && q.y <= 0.09 + 1e-12);
    }
  // Image top (text's first line) is at larger table y than its bottom.
  o.region = {0, 0.3, 0, 0.12};
  const Prepared q = prep(text(), o);
  double y_top_word = 0, y_bottom_word = 1;
  for (const auto& s : q.strokes)
    for (const auto& pt : s.points) {
      if (pt.x < 0.05) {
        y_top_word = std::max(y_top_word, pt.y);
        y_bottom_word = std::min(y_bottom_word, pt.y);
      }
    }
  CHECK_TRUE(y_top_word > 0.08 && y_bottom_word < 0.03);
}

TEST(Prepare, BadInputIsRefusedWithAReason) {
  auto r = prepare(paper(), {});
  CHECK_FALSE(r);
  STRCMP_CONTAINS("no edges found", r.error().c_str());
  r = prepare(cv::Mat(), {});
  CHECK_FALSE(r);
  STRCMP_CONTAINS("empty image", r.error().c_str());
  PrepareOptions o;
  o.region = {0, 0, 0, 0.1};
  r = prepare(shapes().img, o);
  CHECK_FALSE(r);
  STRCMP_CONTAINS("zero or negative size", r.error().c_str());
  o = {};
  o.region = {0, 0.01, 0, 0.01};  // 10 x 10 mm: every stroke is shorter than 50 mm
  o.min_length_m = 0.05;
  r = prepare(text(), o);
  CHECK_FALSE(r);
  STRCMP_CONTAINS("nothing left to draw", r.error().c_str());
}

TEST(Prepare, BundledExamplesMeetTheCoverageAndLengthTargets) {
  for (const char* name : {"house.png", "chelsea.jpg", "astronaut.jpg", "horse.png", "text.png"}) {
    auto img = load_grayscale(sketchbot::test::source(std::string("examples/images/") + name), 300);
    STRCMP_EQUAL("", img.error().c_str());
    // The photos by their edges (automatic mode draws the astronaut as a portrait).
    const bool photo = std::string(name).ends_with(".jpg");
    PrepareOptions o;
    if (photo) o.mode = TraceMode::centerline;
    const Prepared p = prep(img->gray, o);
    const double cov = edge_coverage(p);
    if (cov < 0.99) FAIL((std::string(name) + ": coverage " + std::to_string(cov)).c_str());
    if (pen_down(p) > 1.1 * p.edge_length_m) FAIL(name);
    // The map puts the image in the paper's 150 x 100 mm.
    for (const auto& s : p.strokes)
      for (const auto& q : s.points) CHECK_TRUE(q.x >= 0 && q.x <= 0.15 && q.y >= 0 && q.y <= 0.1);
  }
}

TEST(Prepare, EveryModeHasOneRowAndItsWordReadsBack) {
  // Each TraceMode appears once in the table, automatic first; a word a user may give reads
  // back to its mode, and the words are listed in the table's order.
  const TraceMode all[] = {TraceMode::automatic, TraceMode::ink, TraceMode::centerline,
                           TraceMode::border,    TraceMode::svg, TraceMode::tone,
                           TraceMode::portrait};
  LONGS_EQUAL(std::size(all), modes().size());
  CHECK_TRUE(modes().front().mode == TraceMode::automatic);
  for (TraceMode m : all) {
    int rows = 0;
    for (const ModeRow& r : modes()) rows += r.mode == m;
    LONGS_EQUAL_TEXT(1, rows, to_string(m));
    const ModeRow& r = mode_row(m);
    CHECK_TRUE(r.mode == m);
    CHECK_TRUE(std::string(r.draws).size() > 10);
    if (r.chosen_by_word) {
      CHECK_TRUE(mode_from_word(r.word) == m);
    } else {
      CHECK_FALSE(mode_from_word(r.word).has_value());
    }
    // Only automatic (which picks another row) and svg (given lines) trace nothing themselves.
    CHECK_EQUAL(m == TraceMode::automatic || m == TraceMode::svg, r.lines == nullptr);
  }
  CHECK_FALSE(mode_from_word("contours").has_value());
  STRCMP_EQUAL("auto, ink, centerline, border, tone or portrait", mode_words(", ", " or ").c_str());
}
