// Douglas–Peucker, dropping and the Euler-trail merge, against hand-made cases and invariants.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <numeric>
#include <random>

#include "sketchbot/vision/cleanup.hpp"

using namespace sketchbot::vision;

namespace {

Polyline line(std::initializer_list<cv::Point2d> pts, bool closed = false) {
  Polyline l;
  l.points = pts;
  l.closed = closed;
  return l;
}

double seg_dist(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d ab = b - a;
  const double t = std::clamp((p - a).dot(ab) / ab.dot(ab), 0.0, 1.0);
  return cv::norm(p - (a + t * ab));
}

}  // namespace

TEST_GROUP(Simplify){};

TEST(Simplify, EveryDroppedPointIsWithinTheToleranceOfItsSpan) {
  std::mt19937 rng(7);
  std::normal_distribution<double> n(0, 0.4);
  Polyline l;
  for (int i = 0; i <= 200; ++i) l.points.emplace_back(i * 0.5, 10 * std::sin(i * 0.05) + n(rng));
  Polylines v{l};
  simplify(v, 0.75);
  const auto& s = v[0].points;
  CHECK_TRUE(s.size() < l.points.size() / 4);
  CHECK_TRUE(s.front() == l.points.front());
  CHECK_TRUE(s.back() == l.points.back());
  // Walk the original: each point lies between two kept ones and within tol of their segment.
  std::size_t k = 0;
  for (const auto& p : l.points) {
    if (k + 1 < s.size() && p == s[k + 1]) {
      ++k;
      continue;
    }
    CHECK_TRUE(seg_dist(p, s[k], s[std::min(k + 1, s.size() - 1)]) <= 0.75 + 1e-12);
  }
}

TEST(Simplify, AStraightNoisyLineBecomesTwoPointsAndASquareItsCorners) {
  Polylines v{line({{0, 0}, {1, 0.01}, {2, -0.01}, {3, 0.02}, {4, 0}})};
  simplify(v, 0.05);
  LONGS_EQUAL(2, v[0].points.size());
  Polyline sq;
  sq.closed = true;
  for (int i = 0; i < 10; ++i) sq.points.emplace_back(i, 0);
  for (int i = 0; i < 10; ++i) sq.points.emplace_back(10, i);
  for (int i = 10; i > 0; --i) sq.points.emplace_back(i, 10);
  for (int i = 10; i > 0; --i) sq.points.emplace_back(0, i);
  sq.points.emplace_back(0, 0);
  Polylines w{sq};
  simplify(w, 0.1);
  LONGS_EQUAL(5, w[0].points.size());  // four corners, closed
  CHECK_TRUE(w[0].closed);
  CHECK_TRUE(w[0].points.front() == w[0].points.back());
  DOUBLES_EQUAL(40, w[0].length(), 1e-9);
}

TEST(Simplify, DropShortCountsWhatItRemoves) {
  Polylines v{line({{0, 0}, {0.2, 0}}), line({{0, 0}, {3, 0}}), line({{1, 1}, {1, 1.4}})};
  LONGS_EQUAL(2, drop_short(v, 0.5));
  LONGS_EQUAL(1, v.size());
  DOUBLES_EQUAL(3, v[0].length(), 1e-12);
}

TEST_GROUP(Merge){};

TEST(Merge, ATIsTwoStrokesOrOneWhenTheStemIsRetraced) {
  const Polylines t{line({{0, 0}, {10, 0}}), line({{10, 0}, {20, 0}}), line({{10, 0}, {10, 3}})};
  Polylines a = t;
  LONGS_EQUAL(1, merge_near_ends(a, 0.1, 0));
  LONGS_EQUAL(2, a.size());
  // The straight pair is the one joined.
  bool straight = false;
  for (const auto& l : a) straight = straight || std::abs(l.length() - 20) < 1e-9;
  CHECK_TRUE(straight);
  Polylines b = t;
  LONGS_EQUAL(2, merge_near_ends(b, 0.1, 4));
  LONGS_EQUAL(1, b.size());
  DOUBLES_EQUAL(26, b[0].length(), 1e-9);  // the stem there and back
  Polylines c = t;
  merge_near_ends(c, 0.1, 2.9);  // too short a retrace limit for the 3-long stem
  LONGS_EQUAL(2, c.size());
}

TEST(Merge, APlusBecomesItsTwoStraightLines) {
  Polylines p{line({{0, 0}, {10, 0}}), line({{0, 0}, {0, 10}}), line({{0, 0}, {-10, 0}}),
              line({{0, 0}, {0, -10}})};
  merge_near_ends(p, 0.1, 0);
  LONGS_EQUAL(2, p.size());
  for (const auto& l : p) {
    DOUBLES_EQUAL(20, l.length(), 1e-9);
    DOUBLES_EQUAL(20, cv::norm(l.points.front() - l.points.back()), 1e-9);  // straight through
  }
}

TEST(Merge, ATriangleOfThreeEdgesIsOneClosedStroke) {
  Polylines p{line({{0, 0}, {10, 0}}), line({{5, 8}, {10, 0}}), line({{5, 8}, {0, 0}})};
  merge_near_ends(p, 0.1, 0);
  LONGS_EQUAL(1, p.size());
  CHECK_TRUE(p[0].closed);
  CHECK_TRUE(p[0].points.front() == p[0].points.back());
  DOUBLES_EQUAL(10 + 2 * std::hypot(5, 8), p[0].length(), 1e-9);
}

TEST(Merge, EndsWithinTheRadiusAreLinkedAndFartherOnesAreNot) {
  Polylines p{line({{0, 0}, {10, 0}}), line({{10.3, 0}, {20, 0}}), line({{30, 0}, {40, 0}})};
  merge_near_ends(p, 0.5, 0);
  LONGS_EQUAL(2, p.size());
  DOUBLES_EQUAL(20, p[0].length() + p[1].length() - 10, 1e-9);
  Polylines q{line({{0, 0}, {10, 0}}), line({{10.6, 0}, {20, 0}})};
  LONGS_EQUAL(0, merge_near_ends(q, 0.5, 0));
  LONGS_EQUAL(2, q.size());
}

TEST(Merge, LoopsStayAsTheyAre) {
  Polylines p{line({{0, 0}, {1, 0}, {1, 1}, {0, 0}}, true), line({{5, 5}, {6, 6}})};
  merge_near_ends(p, 0.5, 4);
  LONGS_EQUAL(2, p.size());
  CHECK_TRUE(p[0].closed);
  LONGS_EQUAL(4, p[0].points.size());
}

TEST(Merge, StrokeCountIsTheEulerBoundOnRandomGraphs) {
  // Random graphs on a lattice of nodes: strokes = Σ over connected parts of max(1, odd / 2),
  // and every edge is drawn exactly once (no retracing).
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    const int nodes = 12;
    std::vector<cv::Point2d> at;
    for (int i = 0; i < nodes; ++i) at.emplace_back((i % 4) * 10.0, (i / 4) * 10.0);
    std::uniform_int_distribution<int> pick(0, nodes - 1);
    Polylines p;
    std::vector<int> deg(nodes, 0);
    std::vector<int> comp(nodes);
    std::iota(comp.begin(), comp.end(), 0);
    std::function<int(int)> root = [&](int a) {
      return comp[a] == a ? a : comp[a] = root(comp[a]);
    };
    double total = 0;
    for (int e = 0; e < 14; ++e) {
      const int a = pick(rng), b = pick(rng);
      if (a == b) continue;
      // A bent edge (a midpoint off the chord), so lengths are distinct.
      const cv::Point2d mid = 0.5 * (at[a] + at[b]) + cv::Point2d(0.3 * e, 0.2);
      p.push_back(line({at[a], mid, at[b]}));
      total += p.back().length();
      ++deg[a], ++deg[b];
      comp[root(a)] = root(b);
    }
    std::vector<int> odd(nodes, 0), used(nodes, 0);
    for (int v = 0; v < nodes; ++v) {
      odd[root(v)] += deg[v] % 2;
      used[root(v)] += deg[v] > 0;
    }
    int expect = 0;
    for (int v = 0; v < nodes; ++v)
      if (root(v) == v && used[v]) expect += std::max(1, odd[v] / 2);
    merge_near_ends(p, 0.01, 0);
    LONGS_EQUAL(expect, p.size());
    double drawn = 0;
    for (const auto& l : p) drawn += l.length();
    DOUBLES_EQUAL(total, drawn, 1e-9);
  }
}
