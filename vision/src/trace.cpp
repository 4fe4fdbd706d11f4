#include "sketchbot/vision/trace.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace sketchbot::vision {

double Polyline::length() const {
  double s = 0;
  for (std::size_t i = 1; i < points.size(); ++i) s += cv::norm(points[i] - points[i - 1]);
  return s;
}

namespace {

// A copy of the mask with a one-pixel empty frame, so neighbours never leave the buffer.
struct Grid {
  int w = 0, h = 0;  // padded size
  std::vector<std::uint8_t> px;
  // Neighbour offsets, E SE S SW W NW N NE (orthogonal and diagonal alternate).
  std::array<int, 8> off{};

  explicit Grid(const cv::Mat& mask) : w(mask.cols + 2), h(mask.rows + 2) {
    px.assign(static_cast<std::size_t>(w) * static_cast<std::size_t>(h), 0);
    for (int r = 0; r < mask.rows; ++r) {
      const std::uint8_t* row = mask.ptr<std::uint8_t>(r);
      for (int c = 0; c < mask.cols; ++c) px[idx(c + 1, r + 1)] = row[c] ? 1 : 0;
    }
    off = {1, w + 1, w, w - 1, -1, -w - 1, -w, -w + 1};
  }
  [[nodiscard]] std::size_t idx(int c, int r) const {
    return static_cast<std::size_t>(r) * static_cast<std::size_t>(w) + static_cast<std::size_t>(c);
  }
  [[nodiscard]] bool at(std::size_t i, int d) const {
    return px[static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) +
                                       off[static_cast<std::size_t>(d)])] != 0;
  }
  [[nodiscard]] std::size_t nb(std::size_t i, int d) const {
    return static_cast<std::size_t>(static_cast<std::ptrdiff_t>(i) +
                                    off[static_cast<std::size_t>(d)]);
  }
  [[nodiscard]] int degree(std::size_t i) const {
    int n = 0;
    for (int d = 0; d < 8; ++d) n += at(i, d);
    return n;
  }
  [[nodiscard]] cv::Point2d centre(std::size_t i) const {
    const int r = static_cast<int>(i / static_cast<std::size_t>(w));
    const int c = static_cast<int>(i % static_cast<std::size_t>(w));
    return {c - 1 + 0.5, r - 1 + 0.5};
  }
  void store(cv::Mat& mask) const {
    for (int r = 0; r < mask.rows; ++r) {
      std::uint8_t* row = mask.ptr<std::uint8_t>(r);
      for (int c = 0; c < mask.cols; ++c) row[c] = px[idx(c + 1, r + 1)] ? 255 : 0;
    }
  }
};

enum Dir { E = 0, SE, S, SW, W, NW, N, NE };

void remove_corners(Grid& g, const std::vector<std::size_t>& set) {
  // Corner pixels of staircases: two orthogonal neighbours that touch each other diagonally,
  // and nothing on the opposite side, so every other neighbour still touches one of the two.
  // Only pixels of thin lines (at most three neighbours): on a thick blob's boundary the same
  // pattern is everywhere, and deleting it there would peel the blob from one side.
  for (std::size_t i : set) {
    if (!g.px[i] || g.degree(i) > 3) continue;
    auto on = [&](int d) { return g.at(i, d); };
    if ((on(N) && on(E) && !on(S) && !on(SW) && !on(W)) ||
        (on(E) && on(S) && !on(N) && !on(NW) && !on(W)) ||
        (on(S) && on(W) && !on(N) && !on(NE) && !on(E)) ||
        (on(W) && on(N) && !on(E) && !on(SE) && !on(S)))
      g.px[i] = 0;
  }
}

void thin(Grid& g, bool keep_tips) {
  std::vector<std::size_t> set;
  for (std::size_t i = 0; i < g.px.size(); ++i)
    if (g.px[i]) set.push_back(i);
  // Staircases first: thinning would otherwise erode a 4-connected staircase from its tip
  // (its end pixels have two neighbours) and lose edge pixels.
  remove_corners(g, set);
  // Zhang–Suen's two sub-iterations. Each sub-iteration marks its candidates on the state at
  // its start, as the textbook parallel form does, so a thick line is peeled one layer from
  // each side in turn and the skeleton stays in its middle. The candidates are then deleted one
  // by one, each only if it is still simple at that moment (at least two neighbours, one 0→1
  // transition around it): the parallel form alone erases 2×2 squares and two-pixel-thick
  // diagonals, and deleting only simple pixels keeps every component and every end.
  // Ring P2..P9 = N NE E SE S SW W NW.
  constexpr std::array<int, 8> ring = {N, NE, E, SE, S, SW, W, NW};
  auto simple = [&](std::size_t i, std::array<int, 8>& p) {
    int b = 0;
    for (std::size_t k = 0; k < 8; ++k) b += p[k] = g.at(i, ring[k]);
    if (b < 2 || b > 6) return false;
    int a = 0;
    for (std::size_t k = 0; k < 8; ++k) a += (p[k] == 0 && p[(k + 1) % 8] == 1);
    return a == 1;
  };
  std::vector<std::size_t> marked;
  for (bool changed = true; changed;) {
    changed = false;
    for (int sub = 0; sub < 2; ++sub) {
      marked.clear();
      for (std::size_t i : set) {
        if (!g.px[i]) continue;
        std::array<int, 8> p{};
        if (!simple(i, p)) continue;
        // A tip: two neighbours that touch each other. Zhang–Suen deletes it, and a two- or
        // three-pixel-wide diagonal line (ink) then erodes from both tips to a stub. Canny's
        // one-pixel edges keep the textbook rule: their tips are noise more often than not.
        int b = 0, first = -1;
        for (int k = 0; k < 8; ++k)
          if (p[static_cast<std::size_t>(k)]) {
            ++b;
            if (first < 0) first = k;
          }
        if (keep_tips && b == 2 &&
            (p[static_cast<std::size_t>((first + 1) % 8)] || (first == 0 && p[7])))
          continue;
        // p[0]=P2 (N), p[2]=P4 (E), p[4]=P6 (S), p[6]=P8 (W)
        if (sub == 0 ? (p[0] && p[2] && p[4]) || (p[2] && p[4] && p[6])
                     : (p[0] && p[2] && p[6]) || (p[0] && p[4] && p[6]))
          continue;
        marked.push_back(i);
      }
      for (std::size_t i : marked) {
        std::array<int, 8> p{};
        if (!simple(i, p)) continue;
        g.px[i] = 0;
        changed = true;
      }
    }
  }
  remove_corners(g, set);
}

// Spurs: a chain from an end pixel that reaches a junction (a pixel with three or more
// neighbours) within `max_len` pixels is removed, the junction kept. Thinning a thick line
// leaves such spurs at its corners and ends. A short line between two ends is not a spur.
// One pass, decided on the skeleton before any removal, so a spur's removal cannot make its
// junction's other branches spurs in turn.
void prune(Grid& g, int max_len) {
  if (max_len <= 0) return;
  std::vector<std::size_t> ends, walk, doomed;
  for (std::size_t i = 0; i < g.px.size(); ++i)
    if (g.px[i] && g.degree(i) == 1) ends.push_back(i);
  for (std::size_t e : ends) {
    walk.assign({e});
    std::size_t prev = e, cur = e;
    bool spur = false;
    for (int step = 0; step < max_len; ++step) {
      std::size_t next = prev;
      for (int d = 0; d < 8; ++d) {
        if (!g.at(cur, d)) continue;
        const std::size_t q = g.nb(cur, d);
        if (q != prev && std::find(walk.begin(), walk.end(), q) == walk.end()) {
          next = q;
          break;
        }
      }
      if (next == prev) break;  // the other end of a short line
      if (g.degree(next) >= 3) {
        spur = true;
        break;
      }
      if (g.degree(next) != 2) break;  // an end
      walk.push_back(next);
      prev = cur;
      cur = next;
    }
    if (spur) doomed.insert(doomed.end(), walk.begin(), walk.end());
  }
  for (std::size_t i : doomed) g.px[i] = 0;
}

std::size_t find_root(std::vector<std::size_t>& parent, std::size_t a) {
  while (parent[a] != a) a = parent[a] = parent[parent[a]];
  return a;
}

}  // namespace

void thin_edges(cv::Mat& mask, bool keep_tips) {
  CV_Assert(mask.type() == CV_8UC1);
  Grid g(mask);
  thin(g, keep_tips);
  g.store(mask);
}

Polylines trace_border(const cv::Mat& mask) {
  std::vector<std::vector<cv::Point>> contours;
  cv::findContours(mask.clone(), contours, cv::RETR_LIST, cv::CHAIN_APPROX_NONE);
  Polylines out;
  out.reserve(contours.size());
  for (const auto& c : contours) {
    if (c.size() < 2) continue;  // a single pixel: nothing to draw
    Polyline p;
    p.closed = true;
    p.points.reserve(c.size() + 1);
    for (const cv::Point& q : c) p.points.emplace_back(q.x + 0.5, q.y + 0.5);
    p.points.push_back(p.points.front());
    out.push_back(std::move(p));
  }
  return out;
}

Polylines trace_centerline(const cv::Mat& mask, TraceCounts* counts, int prune_px, bool keep_tips) {
  CV_Assert(mask.type() == CV_8UC1);
  Grid g(mask);
  thin(g, keep_tips);
  if (prune_px > 0) {
    prune(g, prune_px);
    thin(g, keep_tips);  // a junction left with two neighbours can leave a corner pixel
  }
  const std::size_t n = g.px.size();
  // 0 = empty, 1 = chain pixel (two neighbours), 2 = node (end, junction, isolated)
  std::vector<std::uint8_t> kind(n, 0);
  std::vector<std::uint8_t> visited(n, 0);
  std::vector<std::size_t> nodes;
  int skeleton = 0, isolated = 0;
  for (std::size_t i = 0; i < n; ++i) {
    if (!g.px[i]) continue;
    ++skeleton;
    const int deg = g.degree(i);
    kind[i] = deg == 2 ? 1 : 2;
    if (deg != 2) nodes.push_back(i);
    if (deg == 0) ++isolated;
  }
  Polylines out;
  auto emit = [&](const std::vector<std::size_t>& chain, bool closed) {
    Polyline p;
    p.closed = closed;
    p.points.reserve(chain.size());
    for (std::size_t i : chain) p.points.push_back(g.centre(i));
    out.push_back(std::move(p));
  };
  // The other neighbour of a chain pixel, coming from prev.
  auto other = [&](std::size_t cur, std::size_t prev) -> std::size_t {
    for (int d = 0; d < 8; ++d) {
      if (!g.at(cur, d)) continue;
      const std::size_t q = g.nb(cur, d);
      if (q != prev) return q;
    }
    return prev;
  };
  // Adjacent nodes: link each junction cluster by a spanning forest (union-find).
  std::vector<std::size_t> parent(n);
  for (std::size_t i : nodes) parent[i] = i;
  std::vector<std::size_t> chain;
  for (std::size_t a : nodes) {
    for (int d = 0; d < 8; ++d) {
      if (!g.at(a, d)) continue;
      const std::size_t q = g.nb(a, d);
      if (kind[q] == 2) {
        const std::size_t ra = find_root(parent, a), rq = find_root(parent, q);
        if (ra != rq) {
          parent[ra] = rq;
          emit({a, q}, false);
        }
        continue;
      }
      if (visited[q]) continue;
      chain.assign({a, q});
      visited[q] = 1;
      std::size_t prev = a, cur = q;
      bool closed = false;
      for (;;) {
        const std::size_t next = other(cur, prev);
        if (next == prev) break;  // cannot happen for a pixel with two neighbours
        if (kind[next] == 2) {
          chain.push_back(next);
          closed = next == a;
          break;
        }
        if (visited[next]) break;
        visited[next] = 1;
        chain.push_back(next);
        prev = cur;
        cur = next;
      }
      emit(chain, closed);
    }
  }
  // What is left are loops of chain pixels only.
  for (std::size_t s = 0; s < n; ++s) {
    if (kind[s] != 1 || visited[s]) continue;
    visited[s] = 1;
    chain.assign({s});
    std::size_t prev = s, cur = s;
    // First step: the first neighbour in the fixed order.
    for (int d = 0; d < 8; ++d) {
      if (g.at(s, d)) {
        cur = g.nb(s, d);
        break;
      }
    }
    bool closed = false;
    while (cur != s) {
      if (visited[cur]) break;
      visited[cur] = 1;
      chain.push_back(cur);
      const std::size_t next = other(cur, prev);
      prev = cur;
      cur = next;
      if (cur == prev) break;
    }
    if (cur == s && chain.size() >= 3) {
      chain.push_back(s);
      closed = true;
    }
    if (chain.size() >= 2) emit(chain, closed);
  }
  if (counts) {
    counts->skeleton = cv::Mat(mask.size(), CV_8UC1);
    g.store(counts->skeleton);
    counts->skeleton_pixels = skeleton;
    counts->isolated_pixels = isolated;
  }
  return out;
}

void straighten_ends(Polylines& lines, double len_px) {
  if (!(len_px > 0)) return;
  // Ends shared by no other polyline (a node pixel ends several; a junction cluster's pixels
  // are within 1.5 px of each other).
  std::vector<cv::Point2d> ends;
  for (const Polyline& l : lines)
    if (!l.closed && l.points.size() >= 2) {
      ends.push_back(l.points.front());
      ends.push_back(l.points.back());
    }
  auto lone = [&](const cv::Point2d& e) {
    int n = 0;
    for (const cv::Point2d& q : ends) n += cv::norm(q - e) <= 1.5;
    return n == 1;
  };
  for (Polyline& l : lines) {
    if (l.closed || l.points.size() < 3 || l.length() < 4 * len_px) continue;
    for (int side = 0; side < 2; ++side) {
      auto& p = l.points;
      if (side == 1) std::reverse(p.begin(), p.end());
      if (lone(p.front())) {
        // Drop the first len_px of the chain, then go back along the direction of the next
        // 2 × len_px by the same length.
        double arc = 0;
        std::size_t i = 0;
        while (i + 1 < p.size() && arc + cv::norm(p[i + 1] - p[i]) <= len_px) {
          arc += cv::norm(p[i + 1] - p[i]);
          ++i;
        }
        std::size_t j = i;
        double run = 0;
        while (j + 1 < p.size() && run < 2 * len_px) {
          run += cv::norm(p[j + 1] - p[j]);
          ++j;
        }
        const cv::Point2d d = p[i] - p[j];
        const double dl = cv::norm(d);
        if (i > 0 && dl > 0) {
          const cv::Point2d tip = p[i] + d * (arc / dl);
          p.erase(p.begin(), p.begin() + static_cast<std::ptrdiff_t>(i));
          p.insert(p.begin(), tip);
        }
      }
      if (side == 1) std::reverse(p.begin(), p.end());
    }
  }
}

void smooth(Polylines& lines, int passes) {
  std::vector<cv::Point2d> tmp;
  for (Polyline& l : lines) {
    auto& p = l.points;
    if (p.size() < 3) continue;
    for (int k = 0; k < passes; ++k) {
      tmp = p;
      if (l.closed) {
        // Points 0..m-1 are the loop, p[m] == p[0].
        const std::size_t m = p.size() - 1;
        for (std::size_t i = 0; i < m; ++i) {
          const cv::Point2d& a = tmp[(i + m - 1) % m];
          const cv::Point2d& b = tmp[(i + 1) % m];
          p[i] = 0.25 * a + 0.5 * tmp[i] + 0.25 * b;
        }
        p[m] = p[0];
      } else {
        for (std::size_t i = 1; i + 1 < p.size(); ++i)
          p[i] = 0.25 * tmp[i - 1] + 0.5 * tmp[i] + 0.25 * tmp[i + 1];
      }
    }
  }
}

}  // namespace sketchbot::vision
