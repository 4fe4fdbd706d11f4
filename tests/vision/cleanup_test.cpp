// Douglas–Peucker, dropping and the Euler-trail merge, against hand-made cases and invariants.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <cmath>
#include <functional>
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

TEST(Merge, ACombIsOneStrokeWhenItsTeethAreRetraced) {
  // A back of 40 with four teeth of 2: ten odd nodes, five strokes without retracing; with a
  // limit of 3, every tooth is drawn out and back and the comb is one stroke.
  Polylines comb;
  for (int k = 0; k < 5; ++k) comb.push_back(line({{8.0 * k, 0}, {8.0 * (k + 1), 0}}));
  for (int k = 1; k <= 4; ++k) comb.push_back(line({{8.0 * k, 0}, {8.0 * k, 2}}));
  Polylines a = comb;
  merge_near_ends(a, 0.1, 0);
  LONGS_EQUAL(5, a.size());
  Polylines b = comb;
  merge_near_ends(b, 0.1, 3);
  LONGS_EQUAL(1, b.size());
  DOUBLES_EQUAL(40 + 4 * 2 * 2, b[0].length(), 1e-9);
  // A limit under the teeth's length retraces nothing.
  Polylines c = comb;
  merge_near_ends(c, 0.1, 1.9);
  LONGS_EQUAL(5, c.size());
}

TEST(Merge, ThePostmanPairingIsNearTheExactOptimumOnRandomGraphs) {
  // The cost of a drawing: each stroke C (a lift), each retraced length 1. The exact optimum per
  // connected part: over every set of odd-node pairs joined by their shortest paths,
  // Σ paths + C · max(1, unpaired / 2). The greedy pairing (shortest first) stays within 25 %
  // of it, and never draws a path longer than C.
  std::mt19937 rng(5);
  const double C = 25;
  double sum_ratio = 0, worst = 1;
  int graphs = 0;
  for (int trial = 0; trial < 60; ++trial) {
    const int nodes = 10;
    std::vector<cv::Point2d> at;
    for (int i = 0; i < nodes; ++i) at.emplace_back((i % 4) * 10.0, (i / 4) * 10.0);
    std::uniform_int_distribution<int> pick(0, nodes - 1);
    Polylines p;
    std::vector<int> deg(nodes, 0);
    std::vector<std::vector<double>> d(nodes, std::vector<double>(nodes, 1e18));
    for (int v = 0; v < nodes; ++v) d[v][v] = 0;
    double total = 0;
    for (int e = 0; e < 12; ++e) {
      const int a = pick(rng), b = pick(rng);
      if (a == b) continue;
      const cv::Point2d mid = 0.5 * (at[a] + at[b]) + cv::Point2d(0.3 * e, 0.2);
      p.push_back(line({at[a], mid, at[b]}));
      const double len = p.back().length();
      total += len;
      ++deg[a], ++deg[b];
      d[a][b] = d[b][a] = std::min(d[a][b], len);
    }
    for (int k = 0; k < nodes; ++k)
      for (int i = 0; i < nodes; ++i)
        for (int j = 0; j < nodes; ++j) d[i][j] = std::min(d[i][j], d[i][k] + d[k][j]);
    // Parts and their odd nodes.
    std::vector<std::vector<int>> parts;
    std::vector<int> seen(nodes, 0);
    for (int v = 0; v < nodes; ++v) {
      if (seen[v] || deg[v] == 0) continue;
      parts.emplace_back();
      for (int u = 0; u < nodes; ++u)
        if (d[v][u] < 1e17) {
          seen[u] = 1;
          if (deg[u] % 2) parts.back().push_back(u);
        }
    }
    double best = 0;
    for (const auto& odd : parts) {
      // Best over partial matchings: recursion on the first unmatched node (pair it or leave it).
      std::function<double(std::vector<int>, int)> go = [&](std::vector<int> left, int unpaired) {
        if (left.empty()) return C * std::max(1, unpaired / 2);
        const int v = left.back();
        left.pop_back();
        double b = go(left, unpaired + 1);
        for (std::size_t i = 0; i < left.size(); ++i) {
          std::vector<int> rest = left;
          const int u = rest[i];
          rest.erase(rest.begin() + static_cast<std::ptrdiff_t>(i));
          b = std::min(b, d[v][u] + go(rest, unpaired));
        }
        return b;
      };
      best += go(odd, 0);
    }
    merge_near_ends(p, 0.01, C);
    double drawn = 0;
    for (const auto& l : p) drawn += l.length();
    const double got = C * static_cast<double>(p.size()) + (drawn - total);
    const double ratio = got / best;
    CHECK_TRUE(ratio >= 1 - 1e-9);  // the optimum is a lower bound
    worst = std::max(worst, ratio);
    sum_ratio += ratio;
    ++graphs;
  }
  if (worst > 1.25) FAIL(("worst ratio " + std::to_string(worst)).c_str());
  UT_PRINT(("postman greedy / optimum: mean " + std::to_string(sum_ratio / graphs) + ", worst " +
            std::to_string(worst))
               .c_str());
}

TEST_GROUP(Bridge){};

TEST(Bridge, AnEndNearALineIsJoinedToItAndFartherOnesAreNot) {
  // A stem ending 0.3 below a bar's middle: bridged onto (10, 0), the bar split there.
  Polylines t{line({{0, 0}, {20, 0}}), line({{10, -0.3}, {10, -5}})};
  LONGS_EQUAL(1, bridge_gaps(t, 0.5));
  LONGS_EQUAL(3, t.size());
  CHECK_TRUE(t[1].points.front() == cv::Point2d(10, 0));
  // Then it merges as a T: two strokes, or one with the stem retraced.
  Polylines u = t;
  merge_near_ends(u, 0.01, 0);
  LONGS_EQUAL(2, u.size());
  merge_near_ends(t, 0.01, 6);
  LONGS_EQUAL(1, t.size());
  // 0.6 away: left alone. Near the bar's own end: merging's business, not a bridge.
  Polylines far{line({{0, 0}, {20, 0}}), line({{10, -0.6}, {10, -5}})};
  LONGS_EQUAL(0, bridge_gaps(far, 0.5));
  Polylines end{line({{0, 0}, {20, 0}}), line({{20.2, -0.2}, {25, -5}})};
  LONGS_EQUAL(0, bridge_gaps(end, 0.5));
  // A loop split by a bridge opens there and stays one piece.
  Polylines ring{line({{0, 0}, {10, 0}, {10, 10}, {0, 10}, {0, 0}}, true),
                 line({{5, 10.2}, {5, 15}})};
  LONGS_EQUAL(1, bridge_gaps(ring, 0.5));
  LONGS_EQUAL(2, ring.size());
  CHECK_FALSE(ring[0].closed);
  DOUBLES_EQUAL(40, ring[0].length(), 1e-9);
  CHECK_TRUE(ring[0].points.front() == cv::Point2d(5, 10));
}

TEST(Bridge, ManyEndsOnOneSegmentAndLinesThatBothReachAndAreReachedAddOnlyTheirGaps) {
  // A bar drawn right to left, reached by three stems from both sides in no particular order;
  // one stem is itself reached by a fourth line. Bridging adds only the gaps: it once sorted
  // the cuts on a segment by x (wrong for a bar drawn right to left), and moved a reaching end
  // before splitting that same line at indices found before the move, so the pieces ran back
  // and forth (1.17x the length on a hatched portrait, 1.43x on an SVG with tick marks).
  Polylines t{line({{20, 0}, {0, 0}}), line({{5, 0.3}, {5, 6}}), line({{15, -0.2}, {15, -6}}),
              line({{10, 0.4}, {10, 6}}), line({{5.3, 3}, {9, 3}, {9, 8}})};
  auto total = [](const Polylines& ls) {
    double s = 0;
    for (const Polyline& l : ls) s += l.length();
    return s;
  };
  const double before = total(t);
  const int n = bridge_gaps(t, 0.5);
  LONGS_EQUAL(4, n);
  DOUBLES_EQUAL(before + 0.3 + 0.2 + 0.4 + 0.3, total(t), 1e-9);
  // Every piece is straight where it was straight: no piece turns back on itself.
  for (const Polyline& l : t)
    for (std::size_t i = 2; i < l.points.size(); ++i) {
      const cv::Point2d a = l.points[i - 1] - l.points[i - 2], b = l.points[i] - l.points[i - 1];
      CHECK_TRUE(a.dot(b) >= 0);
    }
}
