// Evenly spaced streamlines and their zig-zag links: the tone hatching's lines (tone_detail.hpp).
#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

#include "tone_detail.hpp"

namespace sketchbot::vision::detail {

namespace {

struct GridPoint {
  float x, y;
  int line, seq;
};

// Points of the accepted lines (and of the line being traced), bucketed by cell.
class PointGrid {
 public:
  PointGrid(cv::Size size, double cell)
      : cell_(cell),
        nx_(std::max(1, static_cast<int>(std::ceil(size.width / cell)))),
        ny_(std::max(1, static_cast<int>(std::ceil(size.height / cell)))),
        cells_(static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_)) {}

  void add(const cv::Point2d& p, int line, int seq) {
    cells_[index(p)].push_back({static_cast<float>(p.x), static_cast<float>(p.y), line, seq});
  }
  void remove_line(int line, const std::vector<std::size_t>& touched) {
    for (std::size_t c : touched) {
      auto& v = cells_[c];
      v.erase(
          std::remove_if(v.begin(), v.end(), [&](const GridPoint& g) { return g.line == line; }),
          v.end());
    }
  }
  [[nodiscard]] std::size_t index(const cv::Point2d& p) const {
    const int cx = std::clamp(static_cast<int>(p.x / cell_), 0, nx_ - 1);
    const int cy = std::clamp(static_cast<int>(p.y / cell_), 0, ny_ - 1);
    return static_cast<std::size_t>(cy) * static_cast<std::size_t>(nx_) +
           static_cast<std::size_t>(cx);
  }
  // Is any point within r of p, not counting line `self`'s points whose seq is within
  // `self_gap` of `self_seq`, nor the lines in `skip`?
  [[nodiscard]] bool near(const cv::Point2d& p, double r, int self, int self_seq, int self_gap,
                          int skip_a = -1, int skip_b = -1) const {
    const int reach = static_cast<int>(std::ceil(r / cell_));
    const int cx = static_cast<int>(p.x / cell_), cy = static_cast<int>(p.y / cell_);
    const double r2 = r * r;
    for (int y = std::max(0, cy - reach); y <= std::min(ny_ - 1, cy + reach); ++y)
      for (int x = std::max(0, cx - reach); x <= std::min(nx_ - 1, cx + reach); ++x)
        for (const GridPoint& g :
             cells_[static_cast<std::size_t>(y) * static_cast<std::size_t>(nx_) +
                    static_cast<std::size_t>(x)]) {
          if (g.line == skip_a || g.line == skip_b) continue;
          if (g.line == self && std::abs(g.seq - self_seq) < self_gap) continue;
          const double dx = g.x - p.x, dy = g.y - p.y;
          if (dx * dx + dy * dy < r2) return true;
        }
    return false;
  }

 private:
  double cell_;
  int nx_, ny_;
  std::vector<std::vector<GridPoint>> cells_;
};

bool inside(const cv::Mat& mask, const cv::Point2d& p) {
  const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
  return x >= 0 && y >= 0 && x < mask.cols && y < mask.rows && mask.at<std::uint8_t>(y, x) != 0;
}

// Evenly spaced streamlines of one layer's field inside its mask (Jobard and Lefer).
class Streamlines {
 public:
  // `sep`: the separation at each pixel (CV_32FC1, pixels), at least min_sep.
  Streamlines(const Field& field, double turn, const cv::Mat& mask, const cv::Mat& sep,
              double min_sep)
      : field_(field),
        turn_(turn),
        mask_(mask),
        sepmap_(sep),
        min_sep_(min_sep),
        step_(std::min(0.5, 0.25 * min_sep)),
        grid_(mask.size(), std::max(1.0, 0.5 * min_sep)) {}

  std::vector<std::vector<cv::Point2d>> run() {
    // The lattice is the fallback: every seed it offers that is still free starts a line, and
    // each accepted line seeds its neighbours one pitch away before the lattice goes on.
    const double lattice = 0.5 * min_sep_;
    for (double y = 0.5 * lattice; y < mask_.rows; y += lattice)
      for (double x = 0.5 * lattice; x < mask_.cols; x += lattice) {
        if (try_seed({x, y})) drain();
      }
    return std::move(lines_);
  }

 private:
  [[nodiscard]] double sep_at(const cv::Point2d& p) const {
    const int x = std::clamp(static_cast<int>(p.x), 0, sepmap_.cols - 1);
    const int y = std::clamp(static_cast<int>(p.y), 0, sepmap_.rows - 1);
    return sepmap_.at<float>(y, x);
  }

  bool free_seed(const cv::Point2d& p) const {
    return inside(mask_, p) && !grid_.near(p, 0.95 * sep_at(p), -1, 0, 0);
  }

  bool try_seed(const cv::Point2d& p) {
    if (!free_seed(p)) return false;
    const int id = static_cast<int>(lines_.size());
    std::vector<std::size_t> touched;
    std::vector<cv::Point2d> fwd = trace(p, +1, id, touched);
    std::vector<cv::Point2d> bwd = trace(p, -1, id, touched);
    std::vector<cv::Point2d> line(bwd.rbegin(), bwd.rend());
    line.push_back(p);
    line.insert(line.end(), fwd.begin(), fwd.end());
    double len = 0;
    for (std::size_t i = 1; i < line.size(); ++i) len += cv::norm(line[i] - line[i - 1]);
    if (len < 0.6 * sep_at(p)) {
      grid_.remove_line(id, touched);
      return false;
    }
    grid_.add(p, id, 0);
    lines_.push_back(std::move(line));
    queue_.push_back(lines_.size() - 1);
    return true;
  }

  void drain() {
    while (!queue_.empty()) {
      const std::size_t k = queue_.back();
      queue_.pop_back();
      const std::vector<cv::Point2d> line = lines_[k];  // lines_ grows meanwhile
      double next = 0, arc = 0;
      for (std::size_t i = 1; i < line.size(); ++i) {
        const cv::Point2d d = line[i] - line[i - 1];
        const double len = cv::norm(d);
        if (len <= 0) continue;
        while (next <= arc + len) {
          const cv::Point2d at = line[i - 1] + d * ((next - arc) / len);
          const cv::Point2d n(-d.y / len, d.x / len);
          const double sep = sep_at(at);
          try_seed(at + n * sep);
          try_seed(at - n * sep);
          next += 0.5 * min_sep_;
        }
        arc += len;
      }
    }
  }

  // From the seed along the field, one way (sign), until the mask ends, another line comes
  // within half a pitch, the line comes back near itself, or it has turned too far.
  std::vector<cv::Point2d> trace(const cv::Point2d& seed, int sign, int id,
                                 std::vector<std::size_t>& touched) {
    std::vector<cv::Point2d> out;
    cv::Point2d p = seed;
    cv::Point2d prev = field_.dir(seed.x, seed.y, turn_) * static_cast<double>(sign);
    const int self_gap = static_cast<int>(std::ceil(3 * sep_at(seed) / step_));
    const int max_steps = static_cast<int>(4 * (mask_.cols + mask_.rows) / step_);
    double turned = 0;
    for (int s = 1; s <= max_steps; ++s) {
      cv::Point2d d1 = field_.dir(p.x, p.y, turn_);
      if (d1.dot(prev) < 0) d1 = -d1;
      const cv::Point2d mid = p + d1 * (0.5 * step_);
      cv::Point2d d2 = field_.dir(mid.x, mid.y, turn_);
      if (d2.dot(d1) < 0) d2 = -d2;
      const cv::Point2d q = p + d2 * step_;
      if (!inside(mask_, q)) break;
      const int seq = sign * s;
      if (grid_.near(q, 0.5 * sep_at(q), id, seq, self_gap)) break;
      turned += std::acos(std::clamp(d2.dot(prev), -1.0, 1.0));
      if (turned > 1.5 * M_PI) break;
      out.push_back(q);
      touched.push_back(grid_.index(q));
      grid_.add(q, id, seq);
      prev = d2;
      p = q;
    }
    return out;
  }

  const Field& field_;
  double turn_;
  const cv::Mat& mask_;
  const cv::Mat& sepmap_;
  double min_sep_, step_;
  PointGrid grid_;
  std::vector<std::vector<cv::Point2d>> lines_;
  std::vector<std::size_t> queue_;
};

}  // namespace

std::vector<std::vector<cv::Point2d>> streamlines(const Field& field, double turn,
                                                  const cv::Mat& mask, const cv::Mat& sep,
                                                  double min_sep) {
  return Streamlines(field, turn, mask, sep, min_sep).run();
}

// Links neighbouring line ends into zig-zags: the shortest links first, each end once, no
// cycle, the link inside `mask` and clear of every other line.
int link_zigzag(std::vector<std::vector<cv::Point2d>>& lines, const cv::Mat& mask, double sep,
                Polylines& out) {
  const std::size_t n = lines.size();
  PointGrid grid(mask.size(), std::max(1.0, 0.5 * sep));
  for (std::size_t k = 0; k < n; ++k)
    for (const cv::Point2d& p : lines[k]) grid.add(p, static_cast<int>(k), 0);
  struct Cand {
    double d;
    std::size_t a, b;  // end ids: 2 × line + (0 start, 1 end)
  };
  auto end_point = [&](std::size_t e) {
    const auto& l = lines[e / 2];
    return e % 2 ? l.back() : l.front();
  };
  // Ends bucketed by cell of the link radius.
  const double reach = 1.6 * sep;
  std::vector<Cand> cands;
  {
    std::vector<std::pair<std::size_t, std::size_t>> keyed;  // (cell, end)
    const int nx = std::max(1, static_cast<int>(std::ceil(mask.cols / reach)));
    auto cell_of = [&](const cv::Point2d& p) {
      return static_cast<std::size_t>(std::max(0, static_cast<int>(p.y / reach))) *
                 static_cast<std::size_t>(nx) +
             static_cast<std::size_t>(std::max(0, static_cast<int>(p.x / reach)));
    };
    for (std::size_t e = 0; e < 2 * n; ++e) keyed.emplace_back(cell_of(end_point(e)), e);
    std::sort(keyed.begin(), keyed.end());
    for (std::size_t e = 0; e < 2 * n; ++e) {
      const cv::Point2d p = end_point(e);
      const int cx = static_cast<int>(p.x / reach), cy = static_cast<int>(p.y / reach);
      for (int y = cy - 1; y <= cy + 1; ++y)
        for (int x = cx - 1; x <= cx + 1; ++x) {
          if (x < 0 || y < 0 || x >= nx) continue;
          const std::size_t c = static_cast<std::size_t>(y) * static_cast<std::size_t>(nx) +
                                static_cast<std::size_t>(x);
          auto it = std::lower_bound(keyed.begin(), keyed.end(), std::make_pair(c, std::size_t{0}));
          for (; it != keyed.end() && it->first == c; ++it) {
            const std::size_t f = it->second;
            if (f <= e || f / 2 == e / 2) continue;
            const double d = cv::norm(end_point(f) - p);
            if (d <= reach) cands.push_back({d, e, f});
          }
        }
    }
  }
  std::sort(cands.begin(), cands.end(), [](const Cand& a, const Cand& b) { return a.d < b.d; });
  std::vector<std::size_t> parent(n);
  std::iota(parent.begin(), parent.end(), std::size_t{0});
  auto root = [&](std::size_t k) {
    while (parent[k] != k) k = parent[k] = parent[parent[k]];
    return k;
  };
  constexpr std::size_t kNone = static_cast<std::size_t>(-1);
  std::vector<std::size_t> partner(2 * n, kNone);
  int links = 0;
  for (const Cand& c : cands) {
    if (partner[c.a] != kNone || partner[c.b] != kNone) continue;
    const std::size_t la = c.a / 2, lb = c.b / 2;
    if (root(la) == root(lb)) continue;
    const cv::Point2d a = end_point(c.a), b = end_point(c.b);
    const int samples = std::max(2, static_cast<int>(std::ceil(c.d)));
    bool clear = true;
    for (int i = 0; i <= samples && clear; ++i) {
      const cv::Point2d q = a + (b - a) * (static_cast<double>(i) / samples);
      clear = inside(mask, q) &&
              !grid.near(q, 0.3 * sep, -1, 0, 0, static_cast<int>(la), static_cast<int>(lb));
    }
    if (!clear) continue;
    partner[c.a] = c.b;
    partner[c.b] = c.a;
    parent[root(la)] = root(lb);
    ++links;
  }
  // Walk the chains from a free end.
  std::vector<std::uint8_t> used(n, 0);
  for (std::size_t start = 0; start < 2 * n; ++start) {
    if (used[start / 2] || partner[start] != kNone) continue;
    Polyline pl;
    std::size_t e = start;
    while (e != kNone && !used[e / 2]) {
      const auto& l = lines[e / 2];
      used[e / 2] = 1;
      if (e % 2 == 0)
        pl.points.insert(pl.points.end(), l.begin(), l.end());
      else
        pl.points.insert(pl.points.end(), l.rbegin(), l.rend());
      const std::size_t other = e ^ 1;  // the line's far end
      e = partner[other];
    }
    if (pl.points.size() >= 2) out.push_back(std::move(pl));
  }
  return links;
}

}  // namespace sketchbot::vision::detail
