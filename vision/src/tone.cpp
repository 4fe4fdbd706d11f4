#include "sketchbot/vision/tone.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace sketchbot::vision {

Result<> check(const ToneOptions& o) {
  if (!(o.pen_width_m >= 0.0001) || o.pen_width_m > 0.005)
    return fail("the pen width must be in [0.1, 5] mm");
  if (!(o.layer_cover > 0.02) || o.layer_cover > 0.9)
    return fail("a hatch layer's cover must be in (0.02, 0.9]");
  if (o.layers < 1 || o.layers > kMaxLayers)
    return fail("the hatch layers must be 1 to " + std::to_string(kMaxLayers));
  if (!(o.flow_sigma_m >= 0) || o.flow_sigma_m > 0.05)
    return fail("the flow's smoothing must be in [0, 50] mm");
  if (!(o.tone_blur_m >= 0) || o.tone_blur_m > 0.01)
    return fail("the tone's blur must be in [0, 10] mm");
  if (!(o.scale >= 0) || o.scale > 2) return fail("the tone's scale must be in [0, 2]");
  if (!(o.face_highlights >= 0) || o.face_highlights > 1)
    return fail("the faces' highlights must be a share in [0, 1]");
  return ok();
}

Result<> check(const LineOptions& o) {
  if (!(o.sigma_m > 0) || o.sigma_m > 0.01) return fail("the line sigma must be in (0, 10] mm");
  if (!(o.k > 1) || o.k > 10) return fail("the DoG's k must be in (1, 10]");
  if (!(o.threshold > 0) || o.threshold > 1 || !(o.face_threshold > 0) || o.face_threshold > 1)
    return fail("the line thresholds must be in (0, 1]");
  if (!(o.flow_length_m >= 0) || o.flow_length_m > 0.01)
    return fail("the flow smoothing length must be in [0, 10] mm");
  if (!(o.min_length_m >= 0) || o.min_length_m > 0.1)
    return fail("the salient lines' minimum length must be in [0, 100] mm");
  return ok();
}

cv::Mat tangent_flow(const cv::Mat& gray, double sigma_px) {
  cv::Mat g;
  gray.convertTo(g, CV_32F, 1.0 / 255.0);
  cv::GaussianBlur(g, g, {0, 0}, 1.0);
  cv::Mat gx, gy;
  cv::Sobel(g, gx, CV_32F, 1, 0, 3, 1.0 / 8);
  cv::Sobel(g, gy, CV_32F, 0, 1, 3, 1.0 / 8);
  cv::Mat jxx = gx.mul(gx), jxy = gx.mul(gy), jyy = gy.mul(gy);
  if (sigma_px > 0) {
    for (cv::Mat* m : {&jxx, &jxy, &jyy})
      cv::GaussianBlur(*m, *m, {0, 0}, sigma_px, sigma_px, cv::BORDER_REFLECT);
  }
  // A weak bias towards a 45° tangent (its normal at 135°) where the picture is flat.
  const double trace = cv::mean(jxx)[0] + cv::mean(jyy)[0];
  const double lambda = std::max(0.15 * trace, 1e-9);
  const double nx = -std::sqrt(0.5), ny = std::sqrt(0.5);
  cv::Mat angle(gray.size(), CV_32FC1);
  for (int y = 0; y < gray.rows; ++y) {
    const float* a = jxx.ptr<float>(y);
    const float* b = jxy.ptr<float>(y);
    const float* c = jyy.ptr<float>(y);
    float* out = angle.ptr<float>(y);
    for (int x = 0; x < gray.cols; ++x) {
      const double xx = a[x] + lambda * nx * nx, xy = b[x] + lambda * nx * ny,
                   yy = c[x] + lambda * ny * ny;
      const double grad = 0.5 * std::atan2(2 * xy, xx - yy);  // the major eigenvector
      out[x] = static_cast<float>(grad + M_PI / 2);
    }
  }
  return angle;
}

namespace {

// A box's soft mask (1 inside, falling off over a tenth of its size), for face weights.
cv::Mat face_weight(cv::Size size, const std::vector<cv::Rect>& faces) {
  cv::Mat w(size, CV_32FC1, cv::Scalar(0));
  if (faces.empty()) return w;
  double soft = 0;
  for (const cv::Rect& f : faces) {
    // The head, not only the cascade's box (brows to chin): grown by a fifth, more upwards.
    const int gx = f.width / 10, gy = f.height / 10;
    cv::Rect r(f.x - gx, f.y - 2 * gy, f.width + 2 * gx, f.height + 3 * gy);
    r &= cv::Rect(0, 0, size.width, size.height);
    w(r).setTo(1.0f);
    soft = std::max(soft, 0.1 * std::min(f.width, f.height));
  }
  if (soft > 0.5) cv::GaussianBlur(w, w, {0, 0}, soft);
  return w;
}

// The flow, as the doubled angle's unit vector (so that it interpolates across ±90°).
struct Field {
  cv::Mat c2, s2;  // cos 2θ, sin 2θ
  explicit Field(const cv::Mat& angle) {
    c2.create(angle.size(), CV_32FC1);
    s2.create(angle.size(), CV_32FC1);
    for (int y = 0; y < angle.rows; ++y)
      for (int x = 0; x < angle.cols; ++x) {
        const float a = angle.at<float>(y, x);
        c2.at<float>(y, x) = std::cos(2 * a);
        s2.at<float>(y, x) = std::sin(2 * a);
      }
  }
  [[nodiscard]] static double bilinear(const cv::Mat& m, double x, double y) {
    // Pixel centres at integer + 0.5.
    const double u = std::clamp(x - 0.5, 0.0, m.cols - 1.0);
    const double v = std::clamp(y - 0.5, 0.0, m.rows - 1.0);
    const int x0 = std::min(static_cast<int>(u), m.cols - 2 < 0 ? 0 : m.cols - 2);
    const int y0 = std::min(static_cast<int>(v), m.rows - 2 < 0 ? 0 : m.rows - 2);
    const int x1 = std::min(x0 + 1, m.cols - 1), y1 = std::min(y0 + 1, m.rows - 1);
    const double fx = u - x0, fy = v - y0;
    return (1 - fy) * ((1 - fx) * m.at<float>(y0, x0) + fx * m.at<float>(y0, x1)) +
           fy * ((1 - fx) * m.at<float>(y1, x0) + fx * m.at<float>(y1, x1));
  }
  // The unit direction at (x, y), turned by `turn` (radians), its sign free.
  [[nodiscard]] cv::Point2d dir(double x, double y, double turn) const {
    const double c = bilinear(c2, x, y), s = bilinear(s2, x, y);
    const double a = 0.5 * std::atan2(s, c) + turn;
    return {std::cos(a), std::sin(a)};
  }
};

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

}  // namespace

std::vector<double> tone_levels(const ToneOptions& o) {
  std::vector<double> level(static_cast<std::size_t>(o.layers) + 1, 0.0);
  double white = 1;
  for (int k = 1; k <= o.layers; ++k) {
    white *= 1 - o.layer_cover;
    level[static_cast<std::size_t>(k)] = 1 - white;
  }
  return level;
}

cv::Mat target_darkness(const cv::Mat& gray, double m_per_px, const ToneOptions& o,
                        const std::vector<cv::Rect>& faces) {
  cv::Mat d;
  gray.convertTo(d, CV_32F, -1.0 / 255.0, 1.0);
  const double blur = o.tone_blur_m / m_per_px;
  if (blur > 0.3) cv::GaussianBlur(d, d, {0, 0}, blur, blur, cv::BORDER_REFLECT);
  if (o.face_highlights > 0) {
    for (const cv::Rect& f : faces) {  // the face's own quantile: its highlights' darkness
      const cv::Rect box = f & cv::Rect(0, 0, d.cols, d.rows);
      if (box.area() == 0) continue;
      std::vector<float> v;
      v.reserve(static_cast<std::size_t>(box.area()));
      for (int y = box.y; y < box.y + box.height; ++y)
        for (int x = box.x; x < box.x + box.width; ++x) v.push_back(d.at<float>(y, x));
      const auto at = v.begin() + static_cast<std::ptrdiff_t>(o.face_highlights *
                                                              static_cast<double>(v.size() - 1));
      std::nth_element(v.begin(), at, v.end());
      const cv::Mat w = face_weight(gray.size(), {f});
      cv::Mat light;
      cv::threshold(d, light, *at, 1.0, cv::THRESH_BINARY_INV);  // 1 under the floor
      d = d.mul(1.0 - w.mul(light));
    }
  }
  d *= o.scale;
  cv::min(cv::max(d, 0.0), 1.0, d);
  return d;
}

Polylines hatch_tone(const cv::Mat& gray, double m_per_px, const ToneOptions& o, ToneStats* stats,
                     const cv::Mat& flow, const std::vector<cv::Rect>& faces) {
  ToneStats st;
  st.pitch_m = o.pen_width_m / o.layer_cover;
  // Evenly spaced streamlines end up closer than their seeding distance on average (a line
  // stops half a pitch from another, and converging flow squeezes them): seeded this much
  // wider, a flat tone's lines lie one pitch apart on average (tests/vision/tone_test.cpp).
  constexpr double kSeedWidening = 1.17;
  // Each layer's region is opened and closed with a disc of this share of the pitch: specks
  // and holes too small to hold a line go, the picture's small shapes stay.
  constexpr double kOpenShare = 0.3;
  // A layer's lines are at most w / kLeastCover apart (2.5 mm for a 0.5 mm pen; wider, they
  // show through the blur and cost more SSIM than their finer steps gain); where the layer
  // would be lighter it is not drawn, so the lightest tone drawn is 0.2.
  constexpr double kLeastCover = 0.2;
  const cv::Mat angle = flow.empty() ? tangent_flow(gray, o.flow_sigma_m / m_per_px) : flow;
  const Field field(angle);
  const cv::Mat dark = target_darkness(gray, m_per_px, o, faces);
  Polylines out;
  // A place under k whole layers is C_k dark.
  const std::vector<double> level = tone_levels(o);
  for (int k = 1; k <= o.layers; ++k) {
    // This layer's cover where it is partial: what the layers before it leave of the
    // darkness, 1 − (1 − D) / (1 − C_{k−1}), up to the layer's whole cover; its lines are
    // spaced w / cover apart, so that the tone runs on between the levels instead of in steps.
    const double full = o.layer_cover;
    const double least = std::min(kLeastCover, full);
    const double prev = level[static_cast<std::size_t>(k) - 1];
    cv::Mat cover = 1.0 - (1.0 - dark) / (1.0 - prev);
    cv::min(cover, full, cover);
    cv::Mat mask = cover >= least;
    cv::max(cover, least, cover);
    st.thresholds.push_back(1 - (1 - prev) * (1 - least));
    const double sep = o.pen_width_m / full / m_per_px;
    st.pitches_m.push_back(sep * m_per_px);
    cv::Mat seps;
    cv::divide(kSeedWidening * o.pen_width_m / m_per_px, cover, seps);
    const int open_px = std::max(1, static_cast<int>(std::lround(kOpenShare * sep)));
    const cv::Mat kernel =
        cv::getStructuringElement(cv::MORPH_ELLIPSE, {2 * open_px + 1, 2 * open_px + 1});
    // Specks narrower than half a pitch hold no hatch line; holes that small are closed.
    cv::morphologyEx(mask, mask, cv::MORPH_OPEN, kernel);
    cv::morphologyEx(mask, mask, cv::MORPH_CLOSE, kernel);
    if (cv::countNonZero(mask) == 0) continue;
    const double turn = kLayerAngles[k - 1] * M_PI / 180.0;
    std::vector<std::vector<cv::Point2d>> lines =
        Streamlines(field, turn, mask, seps, kSeedWidening * sep).run();
    if (lines.empty()) continue;
    ++st.layers_drawn;
    st.lines += static_cast<int>(lines.size());
    const double seed_sep = kSeedWidening * sep;
    if (o.link) {
      cv::Mat grown;
      cv::dilate(mask, grown, cv::Mat());
      st.links += link_zigzag(lines, grown, seed_sep, out);
    } else {
      for (auto& l : lines) out.push_back({std::move(l), false});
    }
  }
  for (const Polyline& l : out) st.length_px += l.length();
  if (stats) *stats = std::move(st);
  return out;
}

Polylines fill_area(const cv::Mat& mask, double sep_px, const cv::Mat& flow) {
  Polylines out;
  if (cv::countNonZero(mask) == 0) return out;
  const Field field(flow);
  const cv::Mat seps(mask.size(), CV_32FC1, cv::Scalar(sep_px));
  std::vector<std::vector<cv::Point2d>> lines = Streamlines(field, 0, mask, seps, sep_px).run();
  cv::Mat grown;
  cv::dilate(mask, grown, cv::Mat());
  link_zigzag(lines, grown, sep_px, out);
  return out;
}

Polylines grid_hatching(const cv::Mat& gray, double m_per_px, double pitch_m, int levels) {
  cv::Mat dark;
  gray.convertTo(dark, CV_32F, -1.0 / 255.0, 1.0);
  const double sep = pitch_m / m_per_px;
  const double w = gray.cols, h = gray.rows;
  const double cx = 0.5 * w, cy = 0.5 * h, half = 0.5 * std::hypot(w, h);
  constexpr double kAngles[] = {0, 90, 45, 135};
  Polylines out;
  for (int k = 0; k < levels; ++k) {
    const double thr = static_cast<double>(k + 1) / (levels + 1);
    const double a = kAngles[k % 4] * M_PI / 180.0;
    const cv::Point2d u(std::cos(a), std::sin(a)), n(-u.y, u.x);
    for (double s = -half + 0.5 * sep; s < half; s += sep) {
      bool on = false;
      cv::Point2d from;
      cv::Point2d last;
      for (double t = -half; t <= half; t += 0.5) {
        const cv::Point2d p(cx + s * n.x + t * u.x, cy + s * n.y + t * u.y);
        const int x = static_cast<int>(std::floor(p.x)), y = static_cast<int>(std::floor(p.y));
        const bool in =
            x >= 0 && y >= 0 && x < gray.cols && y < gray.rows && dark.at<float>(y, x) > thr;
        if (in && !on) from = p;
        if (!in && on && cv::norm(last - from) >= 1.0) out.push_back({{from, last}, false});
        on = in;
        if (in) last = p;
      }
      if (on && cv::norm(last - from) >= 1.0) out.push_back({{from, last}, false});
    }
  }
  return out;
}

Polylines salient_lines(const cv::Mat& gray, double m_per_px, const LineOptions& o,
                        const std::vector<cv::Rect>& faces, const cv::Mat& flow,
                        cv::Mat* mask_out) {
  cv::Mat g;
  gray.convertTo(g, CV_32F, 1.0 / 255.0);
  const double s1 = o.sigma_m / m_per_px;
  cv::Mat g1, g2;
  cv::GaussianBlur(g, g1, {0, 0}, s1, s1, cv::BORDER_REFLECT);
  cv::GaussianBlur(g, g2, {0, 0}, o.k * s1, o.k * s1, cv::BORDER_REFLECT);
  cv::Mat dog = g1 - g2;  // negative where darker than the surround
  // Smoothed along the flow (FDoG): a Gaussian over ± flow_length along the tangent.
  const int reach = static_cast<int>(std::ceil(o.flow_length_m / m_per_px));
  if (reach >= 1 && !flow.empty()) {
    cv::Mat acc(dog.size(), CV_32FC1, cv::Scalar(0));
    cv::Mat mx(dog.size(), CV_32FC1), my(dog.size(), CV_32FC1);
    const double sig = std::max(0.5, reach / 2.0);
    double wsum = 0;
    cv::Mat cs(dog.size(), CV_32FC1), sn(dog.size(), CV_32FC1);
    for (int y = 0; y < dog.rows; ++y)
      for (int x = 0; x < dog.cols; ++x) {
        const double a = flow.at<float>(y, x);
        cs.at<float>(y, x) = static_cast<float>(std::cos(a));
        sn.at<float>(y, x) = static_cast<float>(std::sin(a));
      }
    for (int j = -reach; j <= reach; ++j) {
      for (int y = 0; y < dog.rows; ++y)
        for (int x = 0; x < dog.cols; ++x) {
          mx.at<float>(y, x) = static_cast<float>(x) + static_cast<float>(j) * cs.at<float>(y, x);
          my.at<float>(y, x) = static_cast<float>(y) + static_cast<float>(j) * sn.at<float>(y, x);
        }
      cv::Mat shifted;
      cv::remap(dog, shifted, mx, my, cv::INTER_LINEAR, cv::BORDER_REFLECT);
      const double wj = std::exp(-0.5 * j * j / (sig * sig));
      acc += shifted * wj;
      wsum += wj;
    }
    dog = acc / wsum;
  }
  cv::Mat thr(gray.size(), CV_32FC1, cv::Scalar(-o.threshold));
  cv::Mat fw = face_weight(gray.size(), faces);
  if (!faces.empty()) thr -= fw * (o.face_threshold - o.threshold);
  cv::Mat mask = dog < thr;
  if (mask_out) *mask_out = mask.clone();
  Polylines lines = trace_centerline(mask, nullptr, 2);
  smooth(lines, 2);
  // Outside the faces a line must be long, and on paper light enough for it to show: in the
  // dark, the hatching carries the shape and a line only darkens it further.
  const double min_px = o.min_length_m / m_per_px;
  std::erase_if(lines, [&](const Polyline& l) {
    double face = 0, dark = 0;
    for (const cv::Point2d& q : l.points) {
      const int x = std::clamp(static_cast<int>(q.x), 0, gray.cols - 1);
      const int y = std::clamp(static_cast<int>(q.y), 0, gray.rows - 1);
      face += fw.at<float>(y, x);
      dark += 1.0 - g2.at<float>(y, x);
    }
    const double n = static_cast<double>(l.points.size());
    if (face / n > 0.5) return l.length() < 0.5 * min_px;
    return l.length() < 2 * min_px || dark / n > o.max_darkness;
  });
  return lines;
}

}  // namespace sketchbot::vision
