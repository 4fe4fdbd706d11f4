#include "sketchbot/vision/cleanup.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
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
  // Retrace short edges between two odd nodes while their component needs more than one stroke
  // (more than two odd nodes): the pen goes there and back instead of lifting.
  if (retrace_max > 0) {
    std::vector<std::size_t> cand;
    for (std::size_t e = 0; e < m; ++e)
      if (edges[e].a != edges[e].b && lines[edges[e].poly].length() <= retrace_max)
        cand.push_back(e);
    std::sort(cand.begin(), cand.end(), [&](std::size_t x, std::size_t y) {
      const double lx = lines[edges[x].poly].length(), ly = lines[edges[y].poly].length();
      return lx != ly ? lx < ly : x < y;
    });
    for (std::size_t e : cand) {
      const Edge ed = edges[e];
      if (degree[ed.a] % 2 == 0 || degree[ed.b] % 2 == 0 || odd_in[croot(ed.a)] <= 2) continue;
      edges.push_back(ed);
      ++degree[ed.a];
      ++degree[ed.b];
      odd_in[croot(ed.a)] -= 2;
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
