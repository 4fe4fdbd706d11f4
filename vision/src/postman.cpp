#include "sketchbot/vision/postman.hpp"

#include <algorithm>
#include <cstdint>
#include <functional>
#include <numeric>
#include <utility>

namespace sketchbot::vision::postman {
namespace {

constexpr std::size_t npos = static_cast<std::size_t>(-1);

// Union-find with path halving; the root is the lowest member.
struct Sets {
  std::vector<std::size_t> parent;
  explicit Sets(std::size_t n) : parent(n) { std::iota(parent.begin(), parent.end(), 0); }
  std::size_t root(std::size_t a) {
    while (parent[a] != a) a = parent[a] = parent[parent[a]];
    return a;
  }
  void join(std::size_t a, std::size_t b) {
    const std::size_t ra = root(a), rb = root(b);
    if (ra != rb) parent[std::max(ra, rb)] = std::min(ra, rb);
  }
};

cv::Point2d unit(const cv::Point2d& d) {
  const double l = cv::norm(d);
  return l > 0 ? d / l : cv::Point2d(0, 0);
}

}  // namespace

EndGraph cluster_ends(const Polylines& lines, double radius) {
  EndGraph g;
  for (std::size_t k = 0; k < lines.size(); ++k)
    if (!lines[k].closed && lines[k].points.size() >= 2) g.poly.push_back(k);
  const std::size_t ends = 2 * g.poly.size();
  auto end_point = [&](std::size_t end) -> const cv::Point2d& {
    const auto& p = lines[g.poly[end / 2]].points;
    return end % 2 ? p.back() : p.front();
  };
  Sets sets(ends);
  std::vector<std::size_t> by_x(ends);
  std::iota(by_x.begin(), by_x.end(), std::size_t{0});
  std::sort(by_x.begin(), by_x.end(), [&](std::size_t a, std::size_t b) {
    const double xa = end_point(a).x, xb = end_point(b).x;
    return xa != xb ? xa < xb : a < b;
  });
  for (std::size_t i = 0; i < by_x.size(); ++i) {
    for (std::size_t j = i + 1;
         j < by_x.size() && end_point(by_x[j]).x - end_point(by_x[i]).x <= radius; ++j) {
      if (cv::norm(end_point(by_x[i]) - end_point(by_x[j])) <= radius) sets.join(by_x[i], by_x[j]);
    }
  }
  // Compact node ids, in order of their lowest end.
  g.node_of_end.resize(ends);
  std::vector<std::size_t> node_id(ends, npos);
  for (std::size_t e = 0; e < ends; ++e) {
    const std::size_t r = sets.root(e);
    if (node_id[r] == npos) node_id[r] = g.nodes++;
    g.node_of_end[e] = node_id[r];
  }
  return g;
}

Multigraph Multigraph::of(const EndGraph& g) {
  Multigraph m;
  m.nodes = g.nodes;
  m.degree.assign(g.nodes, 0);
  m.edges.reserve(2 * g.poly.size());
  for (std::size_t e = 0; e < g.poly.size(); ++e)
    m.add({g.poly[e], g.node_of_end[2 * e], g.node_of_end[2 * e + 1], true});
  Sets parts(g.nodes);
  for (const Edge& e : m.edges) parts.join(e.a, e.b);
  m.part.resize(g.nodes);
  m.odd_in.assign(g.nodes, 0);
  for (std::size_t v = 0; v < g.nodes; ++v) {
    m.part[v] = parts.root(v);
    m.odd_in[m.part[v]] += m.degree[v] % 2;
  }
  return m;
}

void Multigraph::add(const Edge& e) {
  edges.push_back(e);
  ++degree[e.a];
  ++degree[e.b];
}

int double_shortest_paths(Multigraph& g, const Polylines& lines, double retrace_max) {
  struct Arc {
    std::size_t to, edge;
    double len;
  };
  const std::size_t real = g.edges.size();
  std::vector<std::vector<Arc>> adj(g.nodes);
  for (std::size_t e = 0; e < real; ++e) {
    const Edge& x = g.edges[e];
    if (!x.real || x.a == x.b) continue;
    const double len = lines[x.poly].length();
    adj[x.a].push_back({x.b, e, len});
    adj[x.b].push_back({x.a, e, len});
  }
  // A bounded Dijkstra from every odd node of a part that needs it: candidate pairs and, per
  // source, the edge each reached node was reached by.
  struct Pair {
    double d;
    std::size_t s, t;
  };
  std::vector<Pair> pairs;
  std::vector<std::vector<std::pair<std::size_t, std::size_t>>> tree(g.nodes);  // (node, edge)
  std::vector<double> dist(g.nodes, -1);
  std::vector<std::size_t> via(g.nodes, npos), touched;
  using Item = std::pair<double, std::size_t>;
  std::vector<Item> heap;
  for (std::size_t s = 0; s < g.nodes; ++s) {
    if (g.degree[s] % 2 == 0 || g.odd_in[g.part[s]] <= 2) continue;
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
        if (g.degree[v] % 2 == 1 && s < v) pairs.push_back({d, s, v});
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
  std::vector<std::uint8_t> matched(g.nodes, 0);
  int made = 0;
  for (const Pair& pr : pairs) {
    if (matched[pr.s] || matched[pr.t] || g.odd_in[g.part[pr.s]] <= 2) continue;
    matched[pr.s] = matched[pr.t] = 1;
    // Walk s's tree back from t, doubling each edge.
    auto reached_by = [&](std::size_t v) {
      for (const auto& [node, edge] : tree[pr.s])
        if (node == v) return edge;
      return npos;
    };
    for (std::size_t v = pr.t; v != pr.s;) {
      const Edge copy = g.edges[reached_by(v)];
      g.add(copy);
      v = copy.a == v ? copy.b : copy.a;
    }
    g.odd_in[g.part[pr.s]] -= 2;
    ++made;
  }
  return made;
}

int link_odd_nodes(Multigraph& g) {
  std::vector<std::size_t> pending(g.nodes, npos);
  int links = 0;
  for (std::size_t v = 0; v < g.nodes; ++v) {
    if (g.degree[v] % 2 == 0) continue;
    std::size_t& p = pending[g.part[v]];
    if (p == npos) {
      p = v;
    } else {
      g.add({0, p, v, false});
      g.odd_in[g.part[v]] -= 2;
      p = npos;
      ++links;
    }
  }
  return links;
}

namespace {

// One step of a walk: the node reached, the edge it was reached by (npos at the start) and the
// end of that edge the walk left from.
struct Step {
  std::size_t node;
  std::size_t edge;
  int from;
};

// Incidence lists: (edge, 0) leaves by the edge's front node, (edge, 1) by its back.
using Incidence = std::vector<std::vector<std::pair<std::size_t, int>>>;

// Hierholzer's circuit from `s` over the unused edges of its part: at each node the straightest
// unused real edge (by the directions of the polylines' end segments), then a virtual one.
std::vector<Step> circuit_from(std::size_t s, const Multigraph& g, const Polylines& lines,
                               const Incidence& inc, std::vector<std::uint8_t>& used) {
  const std::vector<Edge>& edges = g.edges;
  // Direction of travel leaving a real edge's end inward, and arriving at its other end.
  auto out_dir = [&](std::size_t e, int from) {
    const auto& p = lines[edges[e].poly].points;
    return from == 0 ? unit(p[1] - p[0]) : unit(p[p.size() - 2] - p.back());
  };
  auto in_dir = [&](std::size_t e, int from) {
    const auto& p = lines[edges[e].poly].points;
    return from == 0 ? unit(p.back() - p[p.size() - 2]) : unit(p[0] - p[1]);
  };
  std::vector<Step> stack{{s, npos, 0}}, circuit;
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
  return circuit;
}

// A circuit's polylines as strokes, cut at its virtual links (rotated to begin right after
// one); a circuit without them is one closed stroke. Strokes of fewer than two points go.
void cut_at_links(const std::vector<Step>& circuit, const Multigraph& g, const Polylines& lines,
                  Polylines& out) {
  const std::vector<Edge>& edges = g.edges;
  // circuit[0] is the start (no edge); circuit[i] arrived by its edge.
  std::vector<Step> walk(circuit.begin() + 1, circuit.end());
  auto first_virtual =
      std::find_if(walk.begin(), walk.end(), [&](const Step& st) { return !edges[st.edge].real; });
  const bool closed = first_virtual == walk.end();
  if (!closed) std::rotate(walk.begin(), first_virtual + 1, walk.end());
  Polyline cur;
  auto flush = [&] {
    if (cur.points.size() >= 2) out.push_back(std::move(cur));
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
  if (closed && cur.points.size() >= 3) {
    if (cur.points.front() != cur.points.back()) cur.points.push_back(cur.points.front());
    cur.closed = true;
  }
  flush();
}

}  // namespace

Polylines euler_strokes(const Multigraph& g, const Polylines& lines) {
  Incidence inc(g.nodes);
  for (std::size_t e = 0; e < g.edges.size(); ++e) {
    inc[g.edges[e].a].emplace_back(e, 0);
    inc[g.edges[e].b].emplace_back(e, 1);
  }
  std::vector<std::uint8_t> used(g.edges.size(), 0), part_done(g.nodes, 0);
  Polylines out;
  for (std::size_t start = 0; start < g.nodes; ++start) {
    const std::size_t c = g.part[start];
    if (part_done[c]) continue;
    part_done[c] = 1;
    // Start at the part's first node with a virtual link, else at its first node.
    std::size_t s = start;
    for (std::size_t v = start; v < g.nodes; ++v) {
      if (g.part[v] != c) continue;
      const bool has_virtual = std::any_of(inc[v].begin(), inc[v].end(),
                                           [&](const auto& x) { return !g.edges[x.first].real; });
      if (has_virtual) {
        s = v;
        break;
      }
    }
    cut_at_links(circuit_from(s, g, lines, inc, used), g, lines, out);
  }
  return out;
}

}  // namespace sketchbot::vision::postman
