// Postman routing of open polylines, in named steps (merge_near_ends in cleanup.hpp runs them
// in order). The polylines are the edges of a graph whose nodes are their ends, clustered.
//   cluster_ends       ends within a radius are one node (a sweep over x, union-find)
//   Multigraph         the edges, each node's degree, each node's connected part
//   double_shortest_paths  the postman's step: odd nodes paired by shortest paths, each path
//                      drawn twice instead of lifting the pen
//   link_odd_nodes     the odd nodes left, paired within their part by virtual links (lifts)
//   euler_strokes      an Euler circuit of each part (Hierholzer, straightest edge first), cut
//                      at the virtual links: the strokes
// Host only; allocates freely.
#pragma once

#include <cstddef>
#include <vector>

#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision::postman {

/// The open polylines with at least two points (`poly`: their indices in the input) and the
/// node of each end: end 2e is the front of edge e, 2e + 1 its back.
struct EndGraph {
  std::vector<std::size_t> poly;
  std::vector<std::size_t> node_of_end;
  std::size_t nodes = 0;
};
/// Ends within `radius` of each other (transitively) are one node; nodes are numbered in order
/// of their lowest end.
EndGraph cluster_ends(const Polylines& lines, double radius);

struct Edge {
  std::size_t poly = 0;      ///< index in the polylines (real edges)
  std::size_t a = 0, b = 0;  ///< nodes at its front and back
  bool real = true;          ///< false: a virtual link, a pen lift
};

struct Multigraph {
  std::size_t nodes = 0;
  std::vector<Edge> edges;        ///< the polylines first, then retraced copies and virtual links
  std::vector<int> degree;        ///< per node
  std::vector<std::size_t> part;  ///< per node: its connected part (the part's lowest node)
  std::vector<int> odd_in;        ///< per part (indexed by its lowest node): odd nodes in it

  /// The graph of an EndGraph's edges.
  static Multigraph of(const EndGraph& g);
  void add(const Edge& e);
};

/// The postman's step: in each part with more than two odd nodes, pairs of odd nodes joined by
/// a shortest path no longer than `retrace_max`, shortest first, while the part still has more
/// than two; each path's edges are doubled. Returns the pairs made (each saves one stroke).
int double_shortest_paths(Multigraph& g, const Polylines& lines, double retrace_max);

/// Pairs the odd nodes of each part by virtual links: afterwards every degree is even.
/// Returns the links added.
int link_odd_nodes(Multigraph& g);

/// Walks an Euler circuit of each part with an edge (every degree must be even), at each node
/// the straightest unused polyline first, and cuts it at the virtual links. A part without
/// virtual links becomes one closed stroke.
Polylines euler_strokes(const Multigraph& g, const Polylines& lines);

}  // namespace sketchbot::vision::postman
