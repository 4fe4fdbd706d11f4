// The postman routing's steps, each on hand-made graphs (merge_near_ends, which runs them in
// order, has its own tests in cleanup_test.cpp).
#include <CppUTest/TestHarness.h>

#include "sketchbot/vision/postman.hpp"

using namespace sketchbot::vision;
using namespace sketchbot::vision::postman;

namespace {

Polyline seg(cv::Point2d a, cv::Point2d b) {
  Polyline l;
  l.points = {a, b};
  return l;
}

// A star: four arms from the centre (0, 0), of lengths 1, 1, 3, 3: five nodes, four odd leaves
// and an even centre.
Polylines star() {
  return {seg({0, 0}, {1, 0}), seg({0, 0}, {0, 1}), seg({0, 0}, {-3, 0}), seg({0, 0}, {0, -3})};
}

bool all_even(const Multigraph& g) {
  for (int d : g.degree)
    if (d % 2) return false;
  return true;
}

}  // namespace

TEST_GROUP(Postman){};

TEST(Postman, EndsWithinTheRadiusAreOneNodeAndLoopsAreNoEdges) {
  Polylines l = {seg({0, 0}, {1, 0}), seg({1.05, 0}, {2, 0}), seg({5, 5}, {6, 5})};
  Polyline loop;
  loop.points = {{0, 0}, {1, 1}, {0, 1}, {0, 0}};
  loop.closed = true;
  l.push_back(loop);
  const EndGraph g = cluster_ends(l, 0.1);
  LONGS_EQUAL(3, g.poly.size());  // the loop is no edge
  LONGS_EQUAL(5, g.nodes);        // (0,0) (1,0)=(1.05,0) (2,0) (5,5) (6,5)
  LONGS_EQUAL(g.node_of_end[1], g.node_of_end[2]);
  CHECK(g.node_of_end[0] != g.node_of_end[1]);
  // A radius too small to join them: every end its own node.
  LONGS_EQUAL(6, cluster_ends(l, 0.01).nodes);
}

TEST(Postman, TheMultigraphCountsDegreesPartsAndOddNodes) {
  Polylines l = star();
  l.push_back(seg({10, 10}, {11, 10}));
  const Multigraph g = Multigraph::of(cluster_ends(l, 0.01));
  LONGS_EQUAL(7, g.nodes);
  LONGS_EQUAL(4, g.degree[0]);  // the centre, the lowest end
  LONGS_EQUAL(4, g.odd_in[g.part[0]]);
  const std::size_t other = g.part[g.nodes - 1];
  CHECK(other != g.part[0]);
  LONGS_EQUAL(2, g.odd_in[other]);
}

TEST(Postman, TheShortestPathBetweenOddNodesIsDoubledWithinTheLimit) {
  const Polylines l = star();
  Multigraph g = Multigraph::of(cluster_ends(l, 0.01));
  // The two short arms' tips are 2 apart through the centre: doubled; the long ones (6) are not
  // needed, the part then has two odd nodes left, which is one stroke.
  LONGS_EQUAL(1, double_shortest_paths(g, l, 10));
  LONGS_EQUAL(6, g.edges.size());  // both short arms drawn twice
  LONGS_EQUAL(2, g.odd_in[g.part[0]]);
  // Within a limit shorter than any path, nothing is doubled.
  Multigraph h = Multigraph::of(cluster_ends(l, 0.01));
  LONGS_EQUAL(0, double_shortest_paths(h, l, 1.5));
  LONGS_EQUAL(4, h.edges.size());
}

TEST(Postman, VirtualLinksMakeEveryDegreeEvenWithinEachPart) {
  Polylines l = star();
  l.push_back(seg({10, 10}, {11, 10}));
  Multigraph g = Multigraph::of(cluster_ends(l, 0.01));
  LONGS_EQUAL(3, link_odd_nodes(g));  // two in the star, one in the segment
  CHECK(all_even(g));
  for (const Edge& e : g.edges) {
    if (!e.real) LONGS_EQUAL(g.part[e.a], g.part[e.b]);
  }
}

TEST(Postman, AnEulerWalkCutAtTheLinksGivesOneStrokePerPairOfOddNodes) {
  const Polylines l = star();
  Multigraph g = Multigraph::of(cluster_ends(l, 0.01));
  link_odd_nodes(g);
  const Polylines s = euler_strokes(g, l);
  LONGS_EQUAL(2, s.size());
  // Straightest first: each stroke runs through the centre along one axis.
  for (const Polyline& p : s) {
    LONGS_EQUAL(3, p.points.size());
    CHECK(p.points[1] == cv::Point2d(0, 0));
    const cv::Point2d d = p.points[2] - p.points[0];
    CHECK(d.x == 0 || d.y == 0);
  }
}

TEST(Postman, APartWithoutOddNodesIsOneClosedStroke) {
  const Polylines l = {seg({0, 0}, {1, 0}), seg({1, 0}, {1, 1}), seg({1, 1}, {0, 1}),
                       seg({0, 1}, {0, 0})};
  Multigraph g = Multigraph::of(cluster_ends(l, 0.01));
  LONGS_EQUAL(0, link_odd_nodes(g));
  const Polylines s = euler_strokes(g, l);
  LONGS_EQUAL(1, s.size());
  CHECK(s[0].closed);
  LONGS_EQUAL(5, s[0].points.size());
  CHECK(s[0].points.front() == s[0].points.back());
}
