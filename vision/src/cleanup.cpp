#include "sketchbot/vision/cleanup.hpp"

#include "sketchbot/vision/postman.hpp"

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

namespace {

// The lines' segments in a grid of radius-wide cells.
struct SegmentGrid {
  struct Seg {
    std::size_t line, i;  // points[i] → points[i + 1]
  };
  double radius;
  std::vector<Seg> segs;
  std::vector<std::pair<std::pair<long, long>, std::size_t>> grid;

  SegmentGrid(const Polylines& lines, double r) : radius(r) {
    for (std::size_t k = 0; k < lines.size(); ++k)
      for (std::size_t i = 0; i + 1 < lines[k].points.size(); ++i) segs.push_back({k, i});
    for (std::size_t j = 0; j < segs.size(); ++j) {
      const auto& p = lines[segs[j].line].points;
      const cv::Point2d a = p[segs[j].i], b = p[segs[j].i + 1];
      for (long x = cell(std::min(a.x, b.x)); x <= cell(std::max(a.x, b.x)); ++x)
        for (long y = cell(std::min(a.y, b.y)); y <= cell(std::max(a.y, b.y)); ++y)
          grid.push_back({{x, y}, j});
    }
    std::sort(grid.begin(), grid.end());
  }
  [[nodiscard]] long cell(double v) const { return static_cast<long>(std::floor(v / radius)); }
  // Every segment in the 3 × 3 cells around e.
  template <class F>
  void near(const cv::Point2d& e, F&& f) const {
    for (long x = cell(e.x) - 1; x <= cell(e.x) + 1; ++x)
      for (long y = cell(e.y) - 1; y <= cell(e.y) + 1; ++y) {
        auto it = std::lower_bound(grid.begin(), grid.end(),
                                   std::make_pair(std::make_pair(x, y), std::size_t{0}));
        for (; it != grid.end() && it->first == std::make_pair(x, y); ++it) f(segs[it->second]);
      }
  }
};

struct Cut {
  std::size_t line, i;  // split lines[line] in segment i at `at`, t along it
  double t;
  cv::Point2d at;
  std::size_t from;  // the line whose end reaches it
  bool front;
};

// For each free end of an open line: the nearest point of another line within the radius, not
// within the radius of that line's own ends (end meeting end is merge's business).
std::vector<Cut> find_cuts(const Polylines& lines, const SegmentGrid& g) {
  const double radius = g.radius;
  std::vector<Cut> cuts;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    const Polyline& l = lines[k];
    if (l.closed || l.points.size() < 2) continue;
    for (int side = 0; side < 2; ++side) {
      const cv::Point2d e = side == 0 ? l.points.front() : l.points.back();
      double best = radius;
      std::optional<Cut> pick;
      g.near(e, [&](const SegmentGrid::Seg& sg) {
        if (sg.line == k) return;
        const auto& p = lines[sg.line].points;
        const cv::Point2d a = p[sg.i], b = p[sg.i + 1];
        const cv::Point2d ab = b - a;
        const double l2 = ab.dot(ab);
        const double t = l2 > 0 ? std::clamp((e - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
        const cv::Point2d q = a + t * ab;
        const double d = cv::norm(e - q);
        if (d >= best) return;
        const Polyline& o = lines[sg.line];
        if (!o.closed &&
            (cv::norm(q - o.points.front()) <= radius || cv::norm(q - o.points.back()) <= radius))
          return;
        best = d;
        pick = Cut{sg.line, sg.i, t, q, k, side == 0};
      });
      if (pick) cuts.push_back(*pick);
    }
  }
  return cuts;
}

// One line split at its cuts (`order`'s from c on that are on it), on the indices the cuts
// were found with; a loop opens at its first cut and ends there.
void split_line(const Polyline& l, std::size_t k, const std::vector<Cut>& cuts,
                const std::vector<std::size_t>& order, std::size_t& c, Polylines& out) {
  std::vector<std::vector<cv::Point2d>> pieces(1);
  for (std::size_t i = 0; i < l.points.size(); ++i) {
    pieces.back().push_back(l.points[i]);
    while (c < order.size() && cuts[order[c]].line == k && cuts[order[c]].i == i) {
      const cv::Point2d at = cuts[order[c]].at;
      pieces.back().push_back(at);
      pieces.emplace_back(1, at);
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

}  // namespace

int bridge_gaps(Polylines& lines, double radius) {
  if (!(radius > 0)) return 0;
  const std::vector<Cut> cuts = find_cuts(lines, SegmentGrid(lines, radius));
  if (cuts.empty()) return 0;
  // Each cut line is split at its cuts, in their order along it (segment, then the parameter
  // along the segment: several ends can reach one segment, from either side); then each
  // reaching end is extended onto its cut point, on the piece of its line that now holds that
  // end.
  std::vector<std::size_t> order(cuts.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t x, std::size_t y) {
    const Cut& a = cuts[x];
    const Cut& b = cuts[y];
    return a.line != b.line ? a.line < b.line : a.i != b.i ? a.i < b.i : a.t < b.t;
  });
  Polylines out;
  std::vector<std::size_t> first_piece(lines.size()), last_piece(lines.size());
  std::size_t c = 0;
  for (std::size_t k = 0; k < lines.size(); ++k) {
    first_piece[k] = out.size();
    if (c >= order.size() || cuts[order[c]].line != k)
      out.push_back(std::move(lines[k]));
    else
      split_line(lines[k], k, cuts, order, c, out);
    last_piece[k] = out.size() - 1;
  }
  for (const Cut& cut : cuts) {
    auto& p = out[cut.front ? first_piece[cut.from] : last_piece[cut.from]].points;
    if (cut.front)
      p.insert(p.begin(), cut.at);
    else
      p.push_back(cut.at);
  }
  lines.swap(out);
  return static_cast<int>(cuts.size());
}

int merge_near_ends(Polylines& lines, double radius, double retrace_max) {
  if (radius <= 0) return 0;
  const postman::EndGraph ends = postman::cluster_ends(lines, radius);
  if (ends.poly.empty()) return 0;
  postman::Multigraph g = postman::Multigraph::of(ends);
  if (retrace_max > 0) postman::double_shortest_paths(g, lines, retrace_max);
  postman::link_odd_nodes(g);
  Polylines strokes = postman::euler_strokes(g, lines);
  // Loops and polylines too short to be an edge stay as they are, in front.
  Polylines out;
  out.reserve(lines.size());
  for (const Polyline& l : lines)
    if (l.closed || l.points.size() < 2) out.push_back(l);
  const int made = static_cast<int>(strokes.size());
  for (Polyline& l : strokes) out.push_back(std::move(l));
  lines.swap(out);
  return static_cast<int>(ends.poly.size()) - made;
}

}  // namespace sketchbot::vision
