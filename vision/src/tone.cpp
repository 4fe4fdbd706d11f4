#include "sketchbot/vision/tone.hpp"

#include "tone_detail.hpp"

#include <algorithm>
#include <cmath>
#include <numeric>
#include <opencv2/imgproc.hpp>

namespace sketchbot::vision {

using detail::face_weight;
using detail::Field;
using detail::link_zigzag;

namespace detail {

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

}  // namespace detail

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
        detail::streamlines(field, turn, mask, seps, kSeedWidening * sep);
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
  std::vector<std::vector<cv::Point2d>> lines = detail::streamlines(field, 0, mask, seps, sep_px);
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

}  // namespace sketchbot::vision
