// A face's hairline and the head's outline as lines (features.hpp, hair_lines): where the skin
// above the brows ends, and where the hair beyond it ends, looked for along rays from the eyes.
#include <algorithm>
#include <cmath>
#include <numbers>
#include <opencv2/imgproc.hpp>

#include "face_detail.hpp"
#include "sketchbot/vision/features.hpp"

namespace sketchbot::vision {

namespace {

using P = cv::Point2d;

// Rays every 6 degrees from the face's up direction to 84 degrees either side: over the
// forehead and the top of the head, and down the temples to about the eyes' height. (To 48 or
// 66 degrees only, the witness read fewer of the 27 photos' faces at 600 s: docs/portraits.md.)
constexpr int kHalfRays = 14;
constexpr double kRayStepDeg = 6;
// The search starts this many eye distances beyond the brows (and the temples' landmarks): the
// brows are dark, a hairline is not in them.
constexpr double kPastBrows = 0.15;
// The hairline is looked for within this many eye distances beyond that start; the head's
// outline this many further (both more than any forehead or hair on the photos).
constexpr double kHairlineReach = 1.1, kOutlineReach = 1.2;
// An edge: the mean of the smoothed picture over this many eye distances on one side differs
// from the mean on the other by at least this share of the face's own contrast (its 90th less
// its 10th percentile); a stray hair or a wrinkle is narrower or fainter.
constexpr double kRun = 0.08, kContrastShare = 0.25;
// The hairline's inner side is skin: within this many robust deviations of the cheeks' grey
// (or that share of the contrast, if more).
constexpr double kDeviations = 3.5;
// A line: at least this many neighbouring rays in a row found it, their radii differing by at
// most this many eye distances; and at least this share of all rays found a hairline.
constexpr int kLeastRun = 5;
constexpr double kJump = 0.12, kFound = 0.5;

P landmark(const Face& f, int k) {
  const cv::Point2f& p = f.landmarks[static_cast<std::size_t>(k)];
  return {p.x, p.y};
}

double sample(const cv::Mat& img, P p) {
  const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
  if (x < 0 || y < 0 || x >= img.cols || y >= img.rows) return std::nan("");
  return img.at<float>(y, x);
}

// The median and the robust spread (1.4826 median absolute deviations) of `v`.
std::pair<double, double> median_spread(std::vector<double> v) {
  if (v.empty()) return {std::nan(""), 0};
  const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
  std::nth_element(v.begin(), mid, v.end());
  const double m = *mid;
  for (double& x : v) x = std::abs(x - m);
  std::nth_element(v.begin(), mid, v.end());
  return {m, 1.4826 * *mid};
}

// The skin's grey: the smoothed picture over both cheeks (between the jaw, the eye and the
// nose, drawn in a little from the landmarks' polygon so that no edge is in it).
std::pair<double, double> skin_tone(const cv::Mat& smooth, const Face& f) {
  cv::Mat mask(smooth.size(), CV_8UC1, cv::Scalar(0));
  for (const std::vector<int>& poly :
       {std::vector<int>{1, 2, 3, 48, 31, 29}, std::vector<int>{15, 14, 13, 54, 35, 29}}) {
    P c(0, 0);
    for (int k : poly) c += landmark(f, k);
    c *= 1.0 / static_cast<double>(poly.size());
    std::vector<cv::Point> pts;
    for (int k : poly) {
      const P q = c + (landmark(f, k) - c) * 0.7;
      pts.emplace_back(static_cast<int>(std::lround(q.x)), static_cast<int>(std::lround(q.y)));
    }
    cv::fillConvexPoly(mask, pts, cv::Scalar(255));
  }
  std::vector<double> v;
  for (int y = 0; y < mask.rows; ++y)
    for (int x = 0; x < mask.cols; ++x)
      if (mask.at<unsigned char>(y, x)) v.push_back(smooth.at<float>(y, x));
  return median_spread(std::move(v));
}

// The profile of the smoothed picture along a ray (from `c` along `u`), every half pixel from
// 0 to `to`; it ends where the ray leaves the picture.
std::vector<double> profile(const cv::Mat& smooth, P c, P u, double to) {
  std::vector<double> v;
  for (double r = 0; r <= to; r += 0.5) {
    const double x = sample(smooth, c + u * r);
    if (std::isnan(x)) break;
    v.push_back(x);
  }
  return v;
}

// A step edge of a profile (half pixels) in [from, to): where the means over `w` samples on
// either side differ by more than `step`, the inner side within `near` of `ref` (NaN: any).
// `first`: the first such run, at its strongest point; else the strongest anywhere. Returns
// the index, or -1.
int first_edge(const std::vector<double>& v, int from, int to, int w, double step, double ref,
               double near, bool first = true) {
  std::vector<double> sum(v.size() + 1, 0);
  for (std::size_t i = 0; i < v.size(); ++i) sum[i + 1] = sum[i] + v[i];
  const auto mean = [&](int a, int b) {
    return (sum[std::size_t(b)] - sum[std::size_t(a)]) / (b - a);
  };
  int best = -1;
  double strongest = 0;
  for (int i = std::max(from, w); i < std::min(to, static_cast<int>(v.size()) - w); ++i) {
    const double in = mean(i - w, i), out = mean(i, i + w), d = std::abs(out - in);
    const bool inner_ok = std::isnan(ref) || std::abs(in - ref) <= near;
    if (d > step && inner_ok) {
      if (d > strongest) {
        strongest = d;
        best = i;
      }
    } else if (best >= 0 && first) {
      break;  // the run of the first edge is over
    }
  }
  return best;
}

// The distance from `c` along `u` to the landmarks' upper rim (the temples, the brows), by the
// farthest crossing of its segments (a ray that crosses a brow twice starts beyond both); 0
// where the ray misses it.
double rim_distance(const std::vector<P>& rim, P c, P u) {
  double best = 0;
  for (std::size_t i = 0; i + 1 < rim.size(); ++i) {
    const P a = rim[i] - c, b = rim[i + 1] - c, e = b - a;
    const double den = u.x * e.y - u.y * e.x;
    if (std::abs(den) < 1e-12) continue;
    const double t = (a.x * e.y - a.y * e.x) / den;  // along the ray
    const double s = (a.x * u.y - a.y * u.x) / den;  // along the segment
    if (t > 0 && s >= 0 && s <= 1) best = std::max(best, t);
  }
  return best;
}

// The runs of neighbouring rays with a radius, smoothed (a median of three) and cut where
// neighbours jump by more than `jump`: each run of `kLeastRun` rays or more as a smooth line.
Polylines runs(const std::vector<double>& radius, const std::vector<P>& dirs, P c, double jump) {
  const std::size_t n = radius.size();
  std::vector<double> r = radius;
  for (std::size_t k = 1; k + 1 < n; ++k) {
    double w[3] = {radius[k - 1], radius[k], radius[k + 1]};
    if (std::isnan(w[0]) || std::isnan(w[1]) || std::isnan(w[2])) continue;
    std::sort(w, w + 3);
    r[k] = w[1];
  }
  Polylines out;
  std::vector<P> pts;
  auto flush = [&] {
    if (static_cast<int>(pts.size()) >= kLeastRun) out.push_back(smooth_curve(pts, false, 0.5));
    pts.clear();
  };
  for (std::size_t k = 0; k < n; ++k) {
    if (std::isnan(r[k]) || (k > 0 && !std::isnan(r[k - 1]) && std::abs(r[k] - r[k - 1]) > jump))
      flush();
    if (!std::isnan(r[k])) pts.push_back(c + dirs[k] * r[k]);
  }
  flush();
  return out;
}

// hair_lines on the head's own part of the picture (`gray`, with the face in its pixels).
HairLines trace_hair(const cv::Mat& gray, const Face& f) {
  HairLines out;
  const double d = f.eye_distance_px();
  cv::Mat smooth;
  gray.convertTo(smooth, CV_32F);
  cv::GaussianBlur(smooth, smooth, cv::Size(), std::max(0.7, 0.03 * d));
  const double contrast = detail::face_contrast(smooth, f.box);
  if (contrast == 0) return out;
  const double floor = kContrastShare * contrast;
  const auto [skin, skin_spread] = skin_tone(smooth, f);
  if (std::isnan(skin)) return out;
  // The face's frame: the eyes' middle, the direction across them and up (away from the mouth).
  P right(0, 0), left(0, 0);
  for (int k = 0; k < 6; ++k) {
    right += landmark(f, 36 + k) * (1.0 / 6);
    left += landmark(f, 42 + k) * (1.0 / 6);
  }
  const P c = (right + left) * 0.5, across = (left - right) * (1.0 / d);
  P up(across.y, -across.x);
  if ((landmark(f, 51) - c).dot(up) > 0) up = -up;
  // The landmarks' upper rim: the jaw's top at the right temple, the brows, the left temple.
  std::vector<P> rim = {landmark(f, 0)};
  for (int k = 17; k <= 26; ++k) rim.push_back(landmark(f, k));
  rim.push_back(landmark(f, 16));
  std::vector<P> dirs;
  std::vector<double> line(2 * kHalfRays + 1, std::nan("")), outline = line;
  const double near = std::max(kDeviations * skin_spread, floor);
  const int w = std::max(2, static_cast<int>(std::lround(2 * kRun * d)));  // half pixels
  int found = 0;
  for (int k = -kHalfRays; k <= kHalfRays; ++k) {
    const double a = k * kRayStepDeg * std::numbers::pi / 180;
    // From the picture's left temple (k < 0) over the top to its right one.
    const P u = up * std::cos(a) + across * std::sin(a);
    dirs.push_back(u);
    const double r0 = rim_distance(rim, c, u);
    if (r0 <= 0) continue;
    const std::size_t i = static_cast<std::size_t>(k + kHalfRays);
    const double reach = r0 + (kPastBrows + kHairlineReach + kOutlineReach) * d;
    const std::vector<double> v = profile(smooth, c, u, reach);
    const int from = static_cast<int>(2 * (r0 + kPastBrows * d));
    const int to = static_cast<int>(2 * (r0 + (kPastBrows + kHairlineReach) * d));
    const int h = first_edge(v, from, to, w, floor, skin, near);
    if (h >= 0) {
      line[i] = 0.5 * h;
      ++found;
    }
    // The head's end: the strongest edge beyond the hair's first fifth of an eye distance
    // (without a hairline, a bald head's or a forehead's, beyond the brows).
    const int o = first_edge(v, h >= 0 ? h + static_cast<int>(0.4 * d) : from,
                             static_cast<int>(v.size()), w, floor, std::nan(""), 0, false);
    if (o >= 0) outline[i] = 0.5 * o;
  }
  if (found >= kFound * static_cast<double>(line.size()))
    out.hairline = runs(line, dirs, c, kJump * d);
  out.outline = runs(outline, dirs, c, kJump * d);
  return out;
}

}  // namespace

HairLines hair_lines(const cv::Mat& gray, const Face& f) {
  if (f.landmarks.size() != 68 || gray.empty()) return {};
  const double d = f.eye_distance_px();
  if (d < 12) return {};  // a forehead of a few pixels: nothing to trace
  // The head's part of the picture: every ray's reach from the eyes' middle, and the blur's.
  const cv::Rect2d lm = cv::boundingRect(f.landmarks);
  const double reach =
      std::max(lm.width, lm.height) + (kPastBrows + kHairlineReach + kOutlineReach + 0.2) * d;
  const cv::Point2d mid(lm.x + 0.5 * lm.width, lm.y + 0.5 * lm.height);
  const cv::Rect roi = cv::Rect(static_cast<int>(mid.x - reach), static_cast<int>(mid.y - reach),
                                static_cast<int>(2 * reach), static_cast<int>(2 * reach)) &
                       cv::Rect(0, 0, gray.cols, gray.rows);
  if (roi.area() == 0) return {};
  HairLines out = trace_hair(gray(roi), f.mapped(1.0, cv::Point2d(roi.x, roi.y)));
  for (Polylines* ls : {&out.hairline, &out.outline})
    for (Polyline& l : *ls)
      for (cv::Point2d& q : l.points) q += cv::Point2d(roi.x, roi.y);
  return out;
}

}  // namespace sketchbot::vision
