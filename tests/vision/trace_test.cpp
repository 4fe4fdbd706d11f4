// Thinning and tracing on masks drawn here, pixel by pixel, with known answers.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <map>
#include <opencv2/imgproc.hpp>
#include <set>

#include "sketchbot/vision/trace.hpp"

using namespace sketchbot::vision;

namespace {

cv::Mat blank(int w = 40, int h = 30) {
  return cv::Mat(h, w, CV_8UC1, cv::Scalar(0));
}
void set(cv::Mat& m, int x, int y) {
  m.at<unsigned char>(y, x) = 255;
}

int components(const cv::Mat& m) {
  cv::Mat labels;
  return cv::connectedComponents(m, labels, 8) - 1;
}

// Pixels (as integer coordinates) a polyline's vertices sit on.
std::set<std::pair<int, int>> pixels_of(const Polyline& l) {
  std::set<std::pair<int, int>> s;
  for (const auto& p : l.points) s.insert({static_cast<int>(p.x), static_cast<int>(p.y)});
  return s;
}

}  // namespace

TEST_GROUP(Thinning){};

TEST(Thinning, KeepsEveryComponentAndEveryEnd) {
  cv::Mat m = blank();
  // A 2x2 square (the parallel Zhang–Suen erases it), a 4-connected staircase, a 2-thick bar
  // (what Canny leaves at worst).
  set(m, 3, 3), set(m, 4, 3), set(m, 3, 4), set(m, 4, 4);
  for (int k = 0; k < 8; ++k) set(m, 10 + k, 3 + k), set(m, 11 + k, 3 + k);
  cv::rectangle(m, {5, 20}, {30, 21}, cv::Scalar(255), cv::FILLED);
  const int before = components(m);
  cv::Mat t = m.clone();
  thin_edges(t);
  LONGS_EQUAL(before, components(t));
  // Ends of the staircase stay (within a pixel), and nothing outside the original appears.
  CHECK_TRUE(t.at<unsigned char>(3, 10) || t.at<unsigned char>(3, 11));
  CHECK_TRUE(t.at<unsigned char>(10, 17) || t.at<unsigned char>(10, 18));
  cv::Mat outside = t & ~m;
  LONGS_EQUAL(0, cv::countNonZero(outside));
  // Thin: no pixel keeps a 2x2 block.
  for (int y = 0; y + 1 < t.rows; ++y)
    for (int x = 0; x + 1 < t.cols; ++x)
      CHECK_FALSE(t.at<unsigned char>(y, x) && t.at<unsigned char>(y, x + 1) &&
                  t.at<unsigned char>(y + 1, x) && t.at<unsigned char>(y + 1, x + 1));
  // Every original pixel is within one pixel of a thinned one.
  cv::Mat near;
  cv::dilate(t, near, cv::getStructuringElement(cv::MORPH_RECT, {3, 3}));
  LONGS_EQUAL(0, cv::countNonZero(m & ~near));
}

TEST(Thinning, StaircaseBecomesADiagonal) {
  cv::Mat m = blank();
  for (int k = 0; k < 10; ++k) set(m, 5 + k, 5 + k), set(m, 6 + k, 5 + k);
  thin_edges(m);
  // An 8-connected diagonal: every pixel has at most two neighbours.
  for (int y = 1; y + 1 < m.rows; ++y)
    for (int x = 1; x + 1 < m.cols; ++x) {
      if (!m.at<unsigned char>(y, x)) continue;
      int n = 0;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) n += (dx || dy) && m.at<unsigned char>(y + dy, x + dx);
      CHECK_TRUE(n <= 2);
    }
}

TEST_GROUP(Centerline){};

TEST(Centerline, AnOpenLineIsOnePolylineEndToEnd) {
  cv::Mat m = blank();
  cv::line(m, {3, 5}, {33, 20}, cv::Scalar(255), 1, cv::LINE_8);
  TraceCounts c;
  Polylines p = trace_centerline(m, &c);
  LONGS_EQUAL(1, p.size());
  CHECK_FALSE(p[0].closed);
  // From one end to the other (either way round).
  const cv::Point2d a(3.5, 5.5), b(33.5, 20.5);
  const bool fwd =
      cv::norm(p[0].points.front() - a) < 1e-9 && cv::norm(p[0].points.back() - b) < 1e-9;
  const bool rev =
      cv::norm(p[0].points.front() - b) < 1e-9 && cv::norm(p[0].points.back() - a) < 1e-9;
  CHECK_TRUE(fwd || rev);
  // Its length is the lattice path's: 15 diagonal and 15 straight steps.
  DOUBLES_EQUAL(15 * std::sqrt(2.0) + 15, p[0].length(), 1e-9);
  LONGS_EQUAL(cv::countNonZero(m), c.skeleton_pixels);
}

TEST(Centerline, ARingIsOneClosedPolyline) {
  cv::Mat m = blank(60, 60);
  cv::circle(m, {30, 30}, 20, cv::Scalar(255), 1, cv::LINE_8);
  Polylines p = trace_centerline(m);
  LONGS_EQUAL(1, p.size());
  CHECK_TRUE(p[0].closed);
  CHECK_TRUE(p[0].points.front() == p[0].points.back());
  DOUBLES_EQUAL(2 * M_PI * 20, p[0].length(), 0.08 * 2 * M_PI * 20);
}

TEST(Centerline, EverySkeletonPixelIsOnExactlyOnePolylineExceptNodes) {
  cv::Mat m = blank(60, 50);
  // A plus, a T and a loop with a tail.
  cv::line(m, {5, 20}, {35, 20}, cv::Scalar(255), 1, cv::LINE_8);
  cv::line(m, {20, 5}, {20, 35}, cv::Scalar(255), 1, cv::LINE_8);
  cv::line(m, {40, 5}, {55, 5}, cv::Scalar(255), 1, cv::LINE_8);
  cv::line(m, {47, 6}, {47, 20}, cv::Scalar(255), 1, cv::LINE_8);
  cv::circle(m, {45, 38}, 6, cv::Scalar(255), 1, cv::LINE_8);
  cv::line(m, {45, 44}, {45, 49}, cv::Scalar(255), 1, cv::LINE_8);
  cv::Mat t = m.clone();
  thin_edges(t);
  Polylines p = trace_centerline(m);
  std::map<std::pair<int, int>, int> seen;
  for (const Polyline& l : p) {
    for (auto px : pixels_of(l)) ++seen[px];
    // Interior vertices are pixels with two neighbours; ends may be shared.
  }
  int shared = 0;
  for (int y = 0; y < t.rows; ++y)
    for (int x = 0; x < t.cols; ++x) {
      if (!t.at<unsigned char>(y, x)) {
        CHECK_EQUAL(0, seen.count(std::make_pair(x, y)));
        continue;
      }
      const int k = seen[std::make_pair(x, y)];
      CHECK_TRUE(k >= 1);
      shared += k > 1;
    }
  // Only junction pixels are shared: the plus, the T and the tail's joint, a few pixels each.
  CHECK_TRUE(shared > 0);
  CHECK_TRUE(shared <= 12);
}

TEST_GROUP(Border){};

TEST(Border, AOnePixelLineIsBorderedOutAndBack) {
  cv::Mat m = blank();
  cv::line(m, {3, 10}, {33, 10}, cv::Scalar(255), 1, cv::LINE_8);
  Polylines p = trace_border(m);
  LONGS_EQUAL(1, p.size());
  CHECK_TRUE(p[0].closed);
  DOUBLES_EQUAL(2 * 30, p[0].length(), 1e-9);  // the paper's method draws it twice
}

TEST(Border, ARingGivesItsOuterAndInnerBorder) {
  cv::Mat m = blank(60, 60);
  cv::circle(m, {30, 30}, 20, cv::Scalar(255), 1, cv::LINE_8);
  Polylines p = trace_border(m);
  LONGS_EQUAL(2, p.size());
}

TEST_GROUP(Smooth){};

TEST(Smooth, KeepsEndsAndLoopsAndMovesLessThanAPixel) {
  cv::Mat m = blank(60, 60);
  cv::line(m, {3, 5}, {50, 21}, cv::Scalar(255), 1, cv::LINE_8);
  cv::circle(m, {30, 40}, 12, cv::Scalar(255), 1, cv::LINE_8);
  Polylines p = trace_centerline(m);
  Polylines q = p;
  smooth(q, 2);  // the default
  LONGS_EQUAL(p.size(), q.size());
  for (std::size_t i = 0; i < p.size(); ++i) {
    LONGS_EQUAL(p[i].points.size(), q[i].points.size());
    if (!p[i].closed) {
      CHECK_TRUE(p[i].points.front() == q[i].points.front());
      CHECK_TRUE(p[i].points.back() == q[i].points.back());
    } else {
      CHECK_TRUE(q[i].points.front() == q[i].points.back());
    }
    for (std::size_t k = 0; k < p[i].points.size(); ++k) {
      const double d = cv::norm(p[i].points[k] - q[i].points[k]);
      if (d >= 0.75) FAIL(("moved " + std::to_string(d)).c_str());
    }
    CHECK_TRUE(q[i].length() <= p[i].length());
  }
}
