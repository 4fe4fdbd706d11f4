#include "sketchbot/vision/cleanup.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <numeric>
#include <optional>
#include <utility>

namespace sketchbot::vision {
namespace {

double dist_to_segment(const cv::Point2d& p, const cv::Point2d& a, const cv::Point2d& b) {
  const cv::Point2d ab = b - a;
  const double l2 = ab.dot(ab);
  if (l2 <= 0) return cv::norm(p - a);
  const double t = std::clamp((p - a).dot(ab) / l2, 0.0, 1.0);
  return cv::norm(p - (a + t * ab));
}

// Marks the points of p[first..last] that Douglas–Peucker keeps (an explicit stack).
void dp_mark(const std::vector<cv::Point2d>& p, std::size_t first, std::size_t last, double tol,
             std::vector<std::uint8_t>& keep,
             std::vector<std::pair<std::size_t, std::size_t>>& stack) {
  keep[first] = keep[last] = 1;
  stack.clear();
  stack.emplace_back(first, last);
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    double worst = -1;
    std::size_t at = a;
    for (std::size_t i = a + 1; i < b; ++i) {
      const double d = dist_to_segment(p[i], p[a], p[b]);
      if (d > worst) {
        worst = d;
        at = i;
      }
    }
    if (worst > tol) {
      keep[at] = 1;
      stack.emplace_back(a, at);
      stack.emplace_back(at, b);
    }
  }
}

}  // namespace

void simplify(Polylines& lines, double tol) {
  std::vector<std::uint8_t> keep;
  std::vector<std::pair<std::size_t, std::size_t>> stack;
  std::vector<cv::Point2d> out;
  for (Polyline& l : lines) {
    auto& p = l.points;
    if (p.size() < 3) continue;
    keep.assign(p.size(), 0);
    if (l.closed) {
      // Split at the point farthest from the first; simplify both halves.
      std::size_t far = 0;
      double worst = -1;
      for (std::size_t i = 1; i + 1 < p.size(); ++i) {
        const double d = cv::norm(p[i] - p[0]);
        if (d > worst) {
          worst = d;
          far = i;
        }
      }
      if (far == 0) continue;
      dp_mark(p, 0, far, tol, keep, stack);
      dp_mark(p, far, p.size() - 1, tol, keep, stack);
    } else {
      dp_mark(p, 0, p.size() - 1, tol, keep, stack);
    }
    out.clear();
    for (std::size_t i = 0; i < p.size(); ++i)
      if (keep[i]) out.push_back(p[i]);
    p.swap(out);
  }
}

int drop_short(Polylines& lines, double min_length) {
  const auto before = lines.size();
  std::erase_if(lines,
                [&](const Polyline& l) { return l.points.size() < 2 || l.length() < min_length; });
  return static_cast<int>(before - lines.size());
}

int bridge_gaps(Polylines& lines, double radius) {
  if (!(radius > 0)) return 0;
  // Segments in a grid of radius-wide cells.
  struct Seg {
    std::size_t line, i;  // points[i] → points[i + 1]
  };
  std::vector<Seg> segs;
  for (std::size_t k = 0; k < lines.size(); ++k)
    for (std::size_t i = 0; i + 1 < lines[k].points.size(); ++i) segs.push_back({k, i});
  auto cell = [&](double v) { return static_cast<long>(std::floor(v / radius)); };
  std::vector<std::pair<std::pair<long, long>, std::size_t>> grid;
  for (std::size_t j = 0; j < segs.size(); ++j) {
    const auto& p = lines[segs[j].line].points;
    const cv::Point2d a = p[segs[j].i], b = p[segs[j].i + 1];
    for (long x = cell(std::min(a.x, b.x)); x <= cell(std::max(a.x, b.x)); ++x)
      for (long y = cell(std::min(a.y, b.y)); y <= cell(std::max(a.y, b.y)); ++y)
        grid.push_back({{x, y}, j});
  }
  std::sort(grid.begin(), grid.end());
  // For each free end of an open line: the nearest point of another line within the radius,
  // not within the radius of that line's own ends (end meeting end is merge's business).
  struct Cut {
    std::size_t line, i;  // split lines[line] in segment i at `at`
    cv::Point2d at;
    std::size_t from;  // the line whose end reaches it
    bool front;
  };
  std::vector<Cut> cuts;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Polyline& l = lines[k];
    if (l.closed || l.points.size() < 2) continue;
    for (int side = 0; side < 2; ++side) {
      const cv::Point2d e = side == 0 ? l.points.front() : l.points.back();
      double best = radius;
      std::optional<Cut> pick;
      for (long x = cell(e.x) - 1; x <= cell(e.x) + 1; ++x)
        for (long y = cell(e.y) - 1; y <= cell(e.y) + 1; ++y) {
          auto it = std::lower_bound(grid.begin(), grid.end(),
                                     std::make_pair(std::make_pair(x, y), std::size_t{0}));
          for (; it != grid.end() && it->first == std::make_pair(x, y); ++it) {
            const Seg& sg = segs[it->second];
            if (sg.line == k) continue;
            const auto& p = lines[sg.line].points;
            const cv::Point2d a = p[sg.i], b = p[sg.i + 1];
            const cv::Point2d ab = b - a;
            const double l2 = ab.dot(ab);
            const double t = l2 > 0 ? std::clamp((e - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
            const cv::Point2d q = a + t * ab;
            const double d = cv::norm(e - q);
            if (d >= best) continue;
            const Polyline& o = lines[sg.line];
            if (!o.closed && (cv::norm(q - o.points.front()) <= radius ||
                              cv::norm(q - o.points.back()) <= radius))
              continue;
            best = d;
            pick = Cut{sg.line, sg.i, q, k, side == 0};
          }
        }
      if (pick) cuts.push_back(*pick);
    }
  }
  if (cuts.empty()) return 0;
  // The reaching ends move onto their cut points; then each cut line is split at its cuts.
  for (const Cut& c : cuts) {
    auto& p = lines[c.from].points;
    if (c.front)
      p.insert(p.begin(), c.at);
    else
      p.push_back(c.at);
  }
  std::sort(cuts.begin(), cuts.end(), [](const Cut& a, const Cut& b) {
    return a.line != b.line ? a.line < b.line : a.i != b.i ? a.i < b.i : a.at.x < b.at.x;
  });
  Polylines out;
  std::size_t c = 0;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    if (c >= cuts.size() || cuts[c].line != k) {
      out.push_back(std::move(lines[k]));
      continue;
    }
    // Split (a loop opens at its first cut and ends there).
    const Polyline& l = lines[k];
    std::vector<std::vector<cv::Point2d>> pieces(1);
    for (std::size_t i = 0; i < l.points.size(); ++i) {
      pieces.back().push_back(l.points[i]);
      while (c < cuts.size() && cuts[c].line == k && cuts[c].i == i) {
        pieces.back().push_back(cuts[c].at);
        pieces.emplace_back(1, cuts[c].at);
        ++c;
      }
    }
    if (l.closed && pieces.size() > 1) {
      // The last piece runs back to the first point: join it onto the first piece.
      auto last = std::move(pieces.back());
      pieces.pop_back();
      last.insert(last.end(), pieces.front().begin() + 1, pieces.front().end());
      pieces.front() = std::move(last);
    }
    for (auto& pc : pieces) {
      Polyline np;
      np.points = std::move(pc);
      np.closed = false;
      out.push_back(std::move(np));
    }
  }
  lines.swap(out);
  return static_cast<int>(cuts.size());
}

int merge_near_ends(Polylines& lines, double radius, double retrace_max) {
  // The graph: open polylines are edges, their ends clustered within `radius` are nodes.
  std::vector<std::size_t> edge_of;  // edge → index in lines
  for (std::size_t k = 0; k < lines.size(); ++k)
    if (!lines[k].closed && lines[k].points.size() >= 2) edge_of.push_back(k);
  const std::size_t m = edge_of.size();
  if (m == 0 || radius <= 0) return 0;
  // End 2e = front of edge e, 2e+1 = back.
  auto end_point = [&](std::size_t end) -> const cv::Point2d& {
    const auto& p = lines[edge_of[end / 2]].points;
    return end % 2 ? p.back() : p.front();
  };
  std::vector<std::size_t> parent(2 * m);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto root = [&](std::size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  };
  {
    std::vector<std::size_t> by_x(2 * m);
    std::iota(by_x.begin(), by_x.end(), std::size_t{0});
    std::sort(by_x.begin(), by_x.end(), [&](std::size_t a, std::size_t b) {
      const double xa = end_point(a).x, xb = end_point(b).x;
      return xa != xb ? xa < xb : a < b;
    });
    for (std::size_t i = 0; i < by_x.size(); ++i) {
      for (std::size_t j = i + 1;
           j < by_x.size() && end_point(by_x[j]).x - end_point(by_x[i]).x <= radius; ++j) {
        if (cv::norm(end_point(by_x[i]) - end_point(by_x[j])) > radius) continue;
        const std::size_t ra = root(by_x[i]), rb = root(by_x[j]);
        if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
      }
    }
  }
  // Compact node ids, in order of their lowest end.
  std::vector<std::size_t> node_of_end(2 * m), node_id(2 * m, static_cast<std::size_t>(-1));
  std::size_t nodes = 0;
  for (std::size_t e = 0; e < 2 * m; ++e) {
    const std::size_t r = root(e);
    if (node_id[r] == static_cast<std::size_t>(-1)) node_id[r] = nodes++;
    node_of_end[e] = node_id[r];
  }

  // Edges of the multigraph: the polylines, retraced copies, and virtual links (pen lifts).
  struct Edge {
    std::size_t poly;  // index in lines; unused for virtual
    std::size_t a, b;  // nodes at its front and back
    bool real;
  };
  std::vector<Edge> edges;
  edges.reserve(2 * m);
  for (std::size_t e = 0; e < m; ++e)
    edges.push_back({edge_of[e], node_of_end[2 * e], node_of_end[2 * e + 1], true});
  std::vector<int> degree(nodes, 0);
  for (const Edge& e : edges) {
    ++degree[e.a];
    ++degree[e.b];
  }
  // Components over nodes.
  std::vector<std::size_t> comp(nodes);
  std::iota(comp.begin(), comp.end(), std::size_t{0});
  auto croot = [&](std::size_t a) {
    while (comp[a] != a) a = comp[a] = comp[comp[a]];
    return a;
  };
  for (const Edge& e : edges) {
    const std::size_t ra = croot(e.a), rb = croot(e.b);
    if (ra != rb) comp[std::max(ra, rb)] = std::min(ra, rb);
  }
  std::vector<int> odd_in(nodes, 0);
  for (std::size_t v = 0; v < nodes; ++v) odd_in[croot(v)] += degree[v] % 2;
  // The postman's step: in each component that needs more than one stroke (more than two odd
  // nodes), pair odd nodes by their shortest paths through the component, shortest first, while
  // the path is no longer than retrace_max and the component still has more than two; each
  // path's edges are doubled (the pen draws them again instead of lifting). Every pair saves
  // one stroke; retrace_max is what a lift costs, as pen-down length.
  if (retrace_max > 0) {
    struct Arc {
      std::size_t to, edge;
      double len;
    };
    std::vector<std::vector<Arc>> adj(nodes);
    std::vector<double> len(m);
    for (std::size_t e = 0; e < m; ++e) {
      len[e] = lines[edges[e].poly].length();
      if (edges[e].a == edges[e].b) continue;
      adj[edges[e].a].push_back({edges[e].b, e, len[e]});
      adj[edges[e].b].push_back({edges[e].a, e, len[e]});
    }
    // Bounded Dijkstra from every odd node of a component that needs it: candidate pairs and,
    // per source, the edge each reached node was reached by.
    struct Pair {
      double d;
      std::size_t s, t;
    };
    std::vector<Pair> pairs;
    std::vector<std::vector<std::pair<std::size_t, std::size_t>>> tree(nodes);  // (node, edge)
    std::vector<double> dist(nodes, -1);
    std::vector<std::size_t> via(nodes, static_cast<std::size_t>(-1)), touched;
    using Item = std::pair<double, std::size_t>;
    std::vector<Item> heap;
    for (std::size_t s = 0; s < nodes; ++s) {
      if (degree[s] % 2 == 0 || odd_in[croot(s)] <= 2) continue;
      heap.assign({{0.0, s}});
      dist[s] = 0;
      touched.assign({s});
      while (!heap.empty()) {
        std::pop_heap(heap.begin(), heap.end(), std::greater<>());
        const auto [d, v] = heap.back();
        heap.pop_back();
        if (d > dist[v]) continue;
        if (v != s) {
          tree[s].emplace_back(v, via[v]);
          if (degree[v] % 2 == 1 && s < v) pairs.push_back({d, s, v});
        }
        for (const Arc& x : adj[v]) {
          const double nd = d + x.len;
          if (nd > retrace_max) continue;
          if (dist[x.to] < 0) touched.push_back(x.to);
          if (dist[x.to] < 0 || nd < dist[x.to]) {
            dist[x.to] = nd;
            via[x.to] = x.edge;
            heap.emplace_back(nd, x.to);
            std::push_heap(heap.begin(), heap.end(), std::greater<>());
          }
        }
      }
      for (std::size_t v : touched) dist[v] = -1;
    }
    std::sort(pairs.begin(), pairs.end(), [](const Pair& x, const Pair& y) {
      return x.d != y.d ? x.d < y.d : x.s != y.s ? x.s < y.s : x.t < y.t;
    });
    std::vector<std::uint8_t> matched(nodes, 0);
    for (const Pair& pr : pairs) {
      if (matched[pr.s] || matched[pr.t] || odd_in[croot(pr.s)] <= 2) continue;
      matched[pr.s] = matched[pr.t] = 1;
      // Walk s's tree back from t, doubling each edge.
      auto reached_by = [&](std::size_t v) {
        for (const auto& [node, edge] : tree[pr.s])
          if (node == v) return edge;
        return static_cast<std::size_t>(-1);
      };
      for (std::size_t v = pr.t; v != pr.s;) {
        const Edge copy = edges[reached_by(v)];
        edges.push_back(copy);
        ++degree[copy.a];
        ++degree[copy.b];
        v = copy.a == v ? copy.b : copy.a;
      }
      odd_in[croot(pr.s)] -= 2;
    }
  }
  // Pair the odd nodes of each component by virtual links; then every node is even.
  {
    std::vector<std::size_t> pending(nodes, static_cast<std::size_t>(-1));
    for (std::size_t v = 0; v < nodes; ++v) {
      if (degree[v] % 2 == 0) continue;
      std::size_t& p = pending[croot(v)];
      if (p == static_cast<std::size_t>(-1)) {
        p = v;
      } else {
        edges.push_back({0, p, v, false});
        ++degree[p];
        ++degree[v];
        p = static_cast<std::size_t>(-1);
      }
    }
  }
  // Incidence lists: (edge, 0) leaves by the edge's front node, (edge, 1) by its back.
  std::vector<std::vector<std::pair<std::size_t, int>>> inc(nodes);
  for (std::size_t e = 0; e < edges.size(); ++e) {
    inc[edges[e].a].emplace_back(e, 0);
    inc[edges[e].b].emplace_back(e, 1);
  }
  auto unit = [](const cv::Point2d& d) {
    const double l = cv::norm(d);
    return l > 0 ? d / l : cv::Point2d(0, 0);
  };
  // Direction of travel leaving a real edge's end inward, and arriving at its other end.
  auto out_dir = [&](std::size_t e, int from) {
    const auto& p = lines[edges[e].poly].points;
    return from == 0 ? unit(p[1] - p[0]) : unit(p[p.size() - 2] - p.back());
  };
  auto in_dir = [&](std::size_t e, int from) {
    const auto& p = lines[edges[e].poly].points;
    return from == 0 ? unit(p.back() - p[p.size() - 2]) : unit(p[0] - p[1]);
  };
  std::vector<std::uint8_t> used(edges.size(), 0);
  struct Step {
    std::size_t node;
    std::size_t edge;  // arrived by; npos at the start
    int from;          // the edge was traversed from its end `from`
  };
  constexpr std::size_t npos = static_cast<std::size_t>(-1);
  Polylines out;
  out.reserve(lines.size());
  for (std::size_t k = 0; k < lines.size(); ++k)
    if (lines[k].closed || lines[k].points.size() < 2) out.push_back(lines[k]);
  std::vector<std::uint8_t> comp_done(nodes, 0);
  std::vector<Step> stack, circuit;
  int strokes_made = 0;
  for (std::size_t start = 0; start < nodes; ++start) {
    const std::size_t c = croot(start);
    if (comp_done[c]) continue;
    comp_done[c] = 1;
    // Start at the component's first node with a virtual link, else at its first node.
    std::size_t s = start;
    for (std::size_t v = start; v < nodes; ++v) {
      if (croot(v) != c) continue;
      const bool has_virtual = std::any_of(inc[v].begin(), inc[v].end(),
                                           [&](const auto& x) { return !edges[x.first].real; });
      if (has_virtual) {
        s = v;
        break;
      }
    }
    // Hierholzer; at each node the straightest unused real edge, then a virtual one.
    stack.assign({{s, npos, 0}});
    circuit.clear();
    while (!stack.empty()) {
      const Step top = stack.back();
      std::size_t best = npos;
      int best_from = 0;
      double best_dot = -2;
      const bool have_dir = top.edge != npos && edges[top.edge].real;
      const cv::Point2d dir = have_dir ? in_dir(top.edge, top.from) : cv::Point2d(0, 0);
      for (const auto& [e, from] : inc[top.node]) {
        if (used[e] || !edges[e].real) continue;
        const double dot = have_dir ? dir.dot(out_dir(e, from)) : 0.0;
        if (best == npos || dot > best_dot + 1e-12) {
          best = e;
          best_from = from;
          best_dot = dot;
        }
      }
      if (best == npos) {
        for (const auto& [e, from] : inc[top.node]) {
          if (!used[e]) {
            best = e;
            best_from = from;
            break;
          }
        }
      }
      if (best == npos) {
        circuit.push_back(top);
        stack.pop_back();
        continue;
      }
      used[best] = 1;
      const std::size_t next = best_from == 0 ? edges[best].b : edges[best].a;
      stack.push_back({next, best, best_from});
    }
    std::reverse(circuit.begin(), circuit.end());
    // circuit[0] is the start (no edge); circuit[i] arrived by its edge. Rotate so that the
    // walk begins right after a virtual link, then cut at every virtual link.
    std::vector<Step> walk(circuit.begin() + 1, circuit.end());
    auto first_virtual = std::find_if(walk.begin(), walk.end(),
                                      [&](const Step& st) { return !edges[st.edge].real; });
    const bool circuit_closed = first_virtual == walk.end();
    if (!circuit_closed) std::rotate(walk.begin(), first_virtual + 1, walk.end());
    Polyline cur;
    auto flush = [&] {
      if (cur.points.size() >= 2) {
        out.push_back(std::move(cur));
        ++strokes_made;
      }
      cur = Polyline{};
    };
    for (const Step& st : walk) {
      if (!edges[st.edge].real) {
        flush();
        continue;
      }
      const auto& p = lines[edges[st.edge].poly].points;
      auto add = [&](const cv::Point2d& q) {
        if (cur.points.empty() || cur.points.back() != q) cur.points.push_back(q);
      };
      if (st.from == 0)
        for (const auto& q : p) add(q);
      else
        for (auto it = p.rbegin(); it != p.rend(); ++it) add(*it);
    }
    if (circuit_closed && cur.points.size() >= 3) {
      if (cur.points.front() != cur.points.back()) cur.points.push_back(cur.points.front());
      cur.closed = true;
    }
    flush();
  }
  const int before = static_cast<int>(m);
  lines.swap(out);
  return before - strokes_made;
}

}  // namespace sketchbot::vision
