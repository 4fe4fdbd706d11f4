// Stroke order: against the exact optimum on small cases, the baselines, ties and seams.
#include <CppUTest/TestHarness.h>

#include <algorithm>
#include <numeric>
#include <random>

#include "sketchbot/vision/order.hpp"

using namespace sketchbot::vision;

namespace {

Polyline seg(cv::Point2d a, cv::Point2d b) {
  Polyline l;
  l.points = {a, b};
  return l;
}

Polylines random_segments(std::mt19937& rng, int n) {
  std::uniform_real_distribution<double> u(0, 100);
  std::uniform_real_distribution<double> d(-8, 8);
  Polylines v;
  for (int i = 0; i < n; ++i) {
    const cv::Point2d a(u(rng), u(rng));
    v.push_back(seg(a, a + cv::Point2d(d(rng), d(rng))));
  }
  return v;
}

// The exact minimum pen-up travel over every order and orientation.
double optimum(const Polylines& v, const cv::Point2d& home) {
  const int n = static_cast<int>(v.size());
  std::vector<int> perm(static_cast<std::size_t>(n));
  std::iota(perm.begin(), perm.end(), 0);
  double best = 1e300;
  do {
    for (int mask = 0; mask < (1 << n); ++mask) {
      double s = 0;
      cv::Point2d at = home;
      for (int k = 0; k < n; ++k) {
        const auto& p = v[static_cast<std::size_t>(perm[static_cast<std::size_t>(k)])].points;
        const bool rev = (mask >> k) & 1;
        s += cv::norm(at - (rev ? p.back() : p.front()));
        at = rev ? p.front() : p.back();
      }
      best = std::min(best, s);
    }
  } while (std::next_permutation(perm.begin(), perm.end()));
  return best;
}

}  // namespace

TEST_GROUP(Order){};

TEST(Order, TravelIsMeasuredFromHome) {
  Polylines v{seg({3, 4}, {10, 4}), seg({10, 8}, {0, 8})};
  DOUBLES_EQUAL(5 + 4, pen_up_travel(v, {0, 0}), 1e-12);
}

TEST(Order, TwoOptIsNeverWorseThanGreedyAndNeverBetterThanTheOptimum) {
  std::mt19937 rng(5);
  double sum_gap_greedy = 0, sum_gap_final = 0;
  for (int trial = 0; trial < 40; ++trial) {
    Polylines v = random_segments(rng, 6);
    const double opt = optimum(v, {0, 0});
    Polylines g = v, f = v, none = v;
    OrderOptions o;
    o.method = OrderMethod::greedy;
    const OrderStats sg = order_strokes(g, o);
    o.method = OrderMethod::two_opt;
    const OrderStats sf = order_strokes(f, o);
    o.method = OrderMethod::none;
    order_strokes(none, o);
    CHECK_TRUE(sf.travel_final <= sg.travel_final + 1e-9);
    CHECK_TRUE(sf.travel_final >= opt - 1e-9);
    CHECK_TRUE(sg.travel_final >= opt - 1e-9);
    DOUBLES_EQUAL(pen_up_travel(f, {0, 0}), sf.travel_final, 1e-9);
    // none keeps the order exactly.
    for (std::size_t i = 0; i < v.size(); ++i) CHECK_TRUE(none[i].points == v[i].points);
    sum_gap_greedy += sg.travel_final / opt - 1;
    sum_gap_final += sf.travel_final / opt - 1;
  }
  // On average 2-opt closes most of greedy's gap to the optimum.
  CHECK_TRUE(sum_gap_final < 0.5 * sum_gap_greedy);
}

TEST(Order, BeatsTheGivenOrderAndPlainGreedyOnManyStrokes) {
  std::mt19937 rng(9);
  Polylines v = random_segments(rng, 300);
  // A few loops too, so seams matter.
  for (int i = 0; i < 40; ++i) {
    Polyline l;
    const cv::Point2d c(5 + 2.2 * i, 50 + 30 * std::sin(i));
    for (int k = 0; k <= 12; ++k)
      l.points.emplace_back(c.x + 3 * std::cos(k * M_PI / 6), c.y + 3 * std::sin(k * M_PI / 6));
    l.points.back() = l.points.front();
    l.closed = true;
    v.push_back(l);
  }
  Polylines plain = v, full = v;
  OrderOptions o;
  o.method = OrderMethod::greedy;
  o.seams = false;
  const OrderStats sp = order_strokes(plain, o);
  o.method = OrderMethod::two_opt;
  o.seams = true;
  const OrderStats sf = order_strokes(full, o);
  CHECK_TRUE(sf.travel_final < 0.3 * sf.travel_given);
  CHECK_TRUE(sf.travel_final < 0.95 * sp.travel_final);
  CHECK_FALSE(sf.budget_spent);
  // Every stroke is still there, each one as itself or reversed (or re-entered, for loops).
  LONGS_EQUAL(v.size(), full.size());
  double len_in = 0, len_out = 0;
  for (const auto& l : v) len_in += l.length();
  for (const auto& l : full) len_out += l.length();
  DOUBLES_EQUAL(len_in, len_out, 1e-9);
}

TEST(Order, TiesGoToTheLowerIndexThenForwards) {
  // Two strokes equally near home; the first listed goes first, unreversed.
  Polylines v{seg({5, 0}, {5, 10}), seg({-5, 0}, {-5, 10})};
  OrderOptions o;
  o.method = OrderMethod::greedy;
  order_strokes(v, o);
  CHECK_TRUE(v[0].points.front() == cv::Point2d(5, 0));
  // A stroke whose two ends are equally far: forwards.
  Polylines w{seg({-3, 4}, {3, 4})};
  order_strokes(w, o);
  CHECK_TRUE(w[0].points.front() == cv::Point2d(-3, 4));
}

TEST(Order, ALoopIsEnteredAtItsNearestVertex) {
  Polyline l;
  l.closed = true;
  l.points = {{10, 10}, {20, 10}, {20, 20}, {10, 20}, {10, 10}};
  Polylines v{l};
  OrderOptions o;
  o.home = {25, 25};
  order_strokes(v, o);
  CHECK_TRUE(v[0].points.front() == cv::Point2d(20, 20));
  CHECK_TRUE(v[0].points.back() == cv::Point2d(20, 20));
  LONGS_EQUAL(5, v[0].points.size());
  o.seams = false;
  Polylines w{l};
  order_strokes(w, o);
  CHECK_TRUE(w[0].points.front() == cv::Point2d(10, 10));
}

TEST(Order, IsDeterministicAndTheBudgetBoundsTwoOpt) {
  std::mt19937 rng(3);
  const Polylines v = random_segments(rng, 200);
  Polylines a = v, b = v, c = v;
  OrderOptions o;
  order_strokes(a, o);
  order_strokes(b, o);
  for (std::size_t i = 0; i < a.size(); ++i) CHECK_TRUE(a[i].points == b[i].points);
  o.two_opt_budget = 1000;
  const OrderStats s = order_strokes(c, o);
  CHECK_TRUE(s.budget_spent);
  CHECK_TRUE(s.evaluations <= 1000);
}

TEST(Order, ConsecutiveStrokesWithinTheJoinRadiusBecomeOne) {
  Polylines v{seg({0, 0}, {10, 0}), seg({10.2, 0}, {20, 0}), seg({30, 0}, {40, 0})};
  OrderOptions o;
  o.method = OrderMethod::none;
  o.join_radius = 0.5;
  const OrderStats s = order_strokes(v, o);
  LONGS_EQUAL(1, s.joins);
  LONGS_EQUAL(2, v.size());
  LONGS_EQUAL(4, v[0].points.size());
}
