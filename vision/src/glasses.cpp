// A face's glasses as lines (features.hpp, glasses_lines): each rim is a dark ridge that rings
// its eye, looked for along rays from the eye's centre.
#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>
#include <utility>

#include "face_detail.hpp"
#include "sketchbot/vision/features.hpp"

namespace sketchbot::vision {

namespace {

using P = cv::Point2d;

constexpr int kRays = 36;  // every 10 degrees
// Where a rim is looked for, in eye distances from the eye's centre: outside the opening and
// inside the cheek, the temple and the nose's middle.
constexpr double kInner = 0.25, kOuter = 0.68;
// A ray finds a ridge where the picture, smoothed, is darker there than on both sides by this
// share of the face's own contrast (its 90th less its 10th percentile).
constexpr double kDepth = 0.15;
// A rim: at least this share of the rays found it (faces without glasses: 0-8 of 36 rays), and
// neighbouring rays' radii differ by at most this many eye distances (in the median).
constexpr double kFound = 0.5, kSmooth = 0.05;

P eye_centre(const Face& f, int first) {
  P c(0, 0);
  for (int k = first; k < first + 6; ++k)
    c += P(f.landmarks[static_cast<std::size_t>(k)].x, f.landmarks[static_cast<std::size_t>(k)].y);
  return c * (1.0 / 6);
}

double sample(const cv::Mat& img, P p) {
  const int x = std::clamp(static_cast<int>(std::lround(p.x)), 0, img.cols - 1);
  const int y = std::clamp(static_cast<int>(std::lround(p.y)), 0, img.rows - 1);
  return img.at<float>(y, x);
}

// The rim round the eye at `c`: its radius along each ray (NaN where none was found), or empty
// when too few rays found one or their radii jump about.
std::vector<double> rim(const cv::Mat& smooth, P c, double d, double depth, double half_w,
                        double half_h) {
  std::vector<double> radius(kRays, std::nan(""));
  const double step = 0.5, side = std::max(1.5, 0.06 * d);
  int found = 0;
  for (int k = 0; k < kRays; ++k) {
    const double a = 2 * std::numbers::pi * k / kRays;
    const P u(std::cos(a), std::sin(a));
    // Outside the eye itself: its lids and lashes are dark too. The opening as an ellipse a
    // little larger than its landmarks, then the ridge's own half width.
    const double ea = 1.15 * half_w, eb = 1.6 * std::max(half_h, 0.1 * d);
    const double lid = ea * eb / std::hypot(eb * u.x, ea * u.y);
    double best = 0;
    for (double r = std::max(kInner * d, lid + side); r <= kOuter * d; r += step) {
      const double v = sample(smooth, c + u * r);
      const double rise =
          std::min(sample(smooth, c + u * (r - side)), sample(smooth, c + u * (r + side))) - v;
      if (rise > depth && rise > best) {
        best = rise;
        radius[static_cast<std::size_t>(k)] = r;
      }
    }
    found += best > 0 ? 1 : 0;
  }
  if (found < kFound * kRays) return {};
  std::vector<double> jumps;
  for (int k = 0; k < kRays; ++k) {
    const double r0 = radius[static_cast<std::size_t>(k)];
    const double r1 = radius[static_cast<std::size_t>((k + 1) % kRays)];
    if (!std::isnan(r0) && !std::isnan(r1)) jumps.push_back(std::abs(r1 - r0));
  }
  if (jumps.empty()) return {};
  std::nth_element(jumps.begin(), jumps.begin() + static_cast<long>(jumps.size() / 2), jumps.end());
  if (jumps[jumps.size() / 2] > kSmooth * d) return {};
  return radius;
}

// The rim as a closed line: gaps filled from the rays on either side, the radii smoothed by a
// median of five (a ray that caught a brow or a lash comes back into line).
Polyline rim_line(P c, const std::vector<double>& radius) {
  std::vector<double> r = radius;
  for (int k = 0; k < kRays; ++k) {
    if (!std::isnan(r[static_cast<std::size_t>(k)])) continue;
    int before = k, after = k;
    while (std::isnan(radius[static_cast<std::size_t>((before + kRays) % kRays)])) --before;
    while (std::isnan(radius[static_cast<std::size_t>(after % kRays)])) ++after;
    const double a = radius[static_cast<std::size_t>((before + kRays) % kRays)];
    const double b = radius[static_cast<std::size_t>(after % kRays)];
    r[static_cast<std::size_t>(k)] =
        a + (b - a) * (k - before) / static_cast<double>(after - before);
  }
  std::vector<double> m(kRays);
  for (int k = 0; k < kRays; ++k) {
    std::array<double, 5> w{};
    for (int j = -2; j <= 2; ++j)
      w[static_cast<std::size_t>(j + 2)] = r[static_cast<std::size_t>((k + j + kRays) % kRays)];
    std::nth_element(w.begin(), w.begin() + 2, w.end());
    m[static_cast<std::size_t>(k)] = w[2];
  }
  // Then a mean of three, so the rays' steps do not show as corners, and a smooth curve.
  std::vector<P> pts;
  for (int k = 0; k < kRays; ++k) {
    const double rk =
        (m[static_cast<std::size_t>((k + kRays - 1) % kRays)] + m[static_cast<std::size_t>(k)] +
         m[static_cast<std::size_t>((k + 1) % kRays)]) /
        3;
    const double a = 2 * std::numbers::pi * k / kRays;
    pts.push_back(c + P(std::cos(a), std::sin(a)) * rk);
  }
  return smooth_curve(pts, true, 0.5);
}

}  // namespace

Polylines glasses_lines(const cv::Mat& gray, const Face& f) {
  if (f.landmarks.size() != 68 || gray.empty()) return {};
  const double d = f.eye_distance_px();
  if (d < 12) return {};  // rims under a few pixels across: nothing to trace
  cv::Mat smooth;
  gray.convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(), std::max(0.7, 0.02 * d));
  const double contrast = detail::face_contrast(smooth, f.box);
  if (contrast == 0) return {};
  const double depth = kDepth * contrast;
  const P right = eye_centre(f, 36), left = eye_centre(f, 42);
  auto half = [&](int first) {  // the opening's half width and half height
    const auto& l = f.landmarks;
    const auto pt = [&](int k) {
      return P(l[static_cast<std::size_t>(k)].x, l[static_cast<std::size_t>(k)].y);
    };
    const P w = pt(first + 3) - pt(first);
    const P h1 = pt(first + 5) - pt(first + 1), h2 = pt(first + 4) - pt(first + 2);
    return std::pair(0.5 * std::hypot(w.x, w.y),
                     0.25 * (std::hypot(h1.x, h1.y) + std::hypot(h2.x, h2.y)));
  };
  const auto [w1, h1] = half(36);
  const auto [w2, h2] = half(42);
  const std::vector<double> r1 = rim(smooth, right, d, depth, w1, h1);
  const std::vector<double> r2 = rim(smooth, left, d, depth, w2, h2);
  if (r1.empty() || r2.empty()) return {};  // glasses have two rims
  Polylines out = {rim_line(right, r1), rim_line(left, r2)};
  // The bridge: from each rim's point facing the other eye, a little above the eyes' line.
  const P across = (left - right) * (1.0 / std::max(1e-9, d));
  auto nearest = [&](const Polyline& l, P toward) {
    P best = l.points.front();
    for (const P& q : l.points)
      if ((q - toward).dot(q - toward) < (best - toward).dot(best - toward)) best = q;
    return best;
  };
  const P mid = (right + left) * 0.5 - P(-across.y, across.x) * (0.1 * d);
  Polyline bridge;
  bridge.points = {nearest(out[0], mid), nearest(out[1], mid)};
  if (std::hypot(bridge.points[1].x - bridge.points[0].x, bridge.points[1].y - bridge.points[0].y) >
      0.05 * d)
    out.push_back(bridge);
  return out;
}

}  // namespace sketchbot::vision
