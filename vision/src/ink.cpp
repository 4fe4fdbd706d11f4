#include "sketchbot/vision/ink.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

Result<> check(const InkOptions& o) {
  if (o.background_px < -1 || o.background_px > 255)
    return fail("the paper background disc must be in [0, 255] px (or automatic)");
  if (o.threshold < -1 || o.threshold > 255)
    return fail("the ink threshold must be in [0, 255] (or Otsu)");
  return ok();
}

namespace {

// Otsu's threshold on a 256-bin histogram: the t maximising the between-class variance of
// [0, t] and (t, 255].
int otsu(const std::array<double, 256>& hist) {
  double n = 0, sum = 0;
  for (int i = 0; i < 256; ++i) {
    n += hist[static_cast<std::size_t>(i)];
    sum += i * hist[static_cast<std::size_t>(i)];
  }
  double w0 = 0, s0 = 0, best_b = -1;
  int best = 0;
  for (int t = 0; t < 255; ++t) {
    w0 += hist[static_cast<std::size_t>(t)];
    s0 += t * hist[static_cast<std::size_t>(t)];
    const double w1 = n - w0;
    if (w0 <= 0 || w1 <= 0) continue;
    const double d = s0 / w0 - (sum - s0) / w1;
    const double b = w0 * w1 * d * d;
    if (b > best_b) {
      best_b = b;
      best = t;
    }
  }
  return best;
}

}  // namespace

Ink find_ink(const cv::Mat& gray, const InkOptions& o) {
  CV_Assert(gray.type() == CV_8UC1 && !gray.empty());
  Ink ink;
  const int longer = std::max(gray.cols, gray.rows);
  ink.background_px = o.background_px >= 0 ? o.background_px : std::max(15, (longer / 20) | 1);
  cv::Mat flat;
  if (ink.background_px > 0) {
    cv::Mat paper;
    const int d = ink.background_px | 1;
    cv::morphologyEx(gray, paper, cv::MORPH_CLOSE,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {d, d}), {-1, -1}, 1,
                     cv::BORDER_REPLICATE);
    // gray / paper, scaled to 255 (paper = 255); rounding to the nearest.
    flat.create(gray.size(), CV_8UC1);
    for (int r = 0; r < gray.rows; ++r) {
      const std::uint8_t* g = gray.ptr<std::uint8_t>(r);
      const std::uint8_t* p = paper.ptr<std::uint8_t>(r);
      std::uint8_t* f = flat.ptr<std::uint8_t>(r);
      for (int c = 0; c < gray.cols; ++c) {
        const int den = std::max<int>(p[c], 1);
        f[c] = static_cast<std::uint8_t>(std::min(255, (g[c] * 255 + den / 2) / den));
      }
    }
  } else {
    flat = gray;
  }
  std::array<double, 256> hist{};
  for (int r = 0; r < flat.rows; ++r) {
    const std::uint8_t* f = flat.ptr<std::uint8_t>(r);
    for (int c = 0; c < flat.cols; ++c) hist[f[c]] += 1;
  }
  ink.threshold = o.threshold >= 0 ? o.threshold : otsu(hist);
  // Class means at the threshold used.
  double n0 = 0, s0 = 0, n1 = 0, s1 = 0;
  for (int i = 0; i < 256; ++i) {
    const double h = hist[static_cast<std::size_t>(i)];
    (i <= ink.threshold ? n0 : n1) += h;
    (i <= ink.threshold ? s0 : s1) += i * h;
  }
  const double m0 = n0 > 0 ? s0 / n0 : 0, m1 = n1 > 0 ? s1 / n1 : 255;
  ink.contrast = n0 > 0 && n1 > 0 ? m1 - m0 : 0;
  // Two tones: the share of pixels in the darkest or the lightest quarter of the grey range.
  {
    const int extreme = cv::countNonZero(gray < 64) + cv::countNonZero(gray > 191);
    ink.two_tone_share = static_cast<double>(extreme) / static_cast<double>(gray.total());
  }

  cv::threshold(flat, ink.mask, ink.threshold, 255, cv::THRESH_BINARY_INV);
  // Hysteresis, as Canny's: a connected piece of ink is kept only where some pixel of it is
  // darker than halfway between the threshold and the ink's mean. Faint marks near the
  // threshold (a page's ruled lines, shading the flattening left) break up into dashes and
  // speckle otherwise, each a pen lift.
  ink.strong = static_cast<int>(std::floor(0.5 * (m0 + ink.threshold)));
  {
    cv::Mat labels;
    const int n = cv::connectedComponents(ink.mask, labels, 8, CV_32S);
    std::vector<std::uint8_t> keep(static_cast<std::size_t>(n), 0);
    for (int r = 0; r < flat.rows; ++r) {
      const std::uint8_t* f = flat.ptr<std::uint8_t>(r);
      const int* l = labels.ptr<int>(r);
      for (int c = 0; c < flat.cols; ++c)
        if (l[c] > 0 && f[c] <= ink.strong) keep[static_cast<std::size_t>(l[c])] = 1;
    }
    n0 = 0;
    for (int r = 0; r < flat.rows; ++r) {
      const int* l = labels.ptr<int>(r);
      std::uint8_t* m = ink.mask.ptr<std::uint8_t>(r);
      for (int c = 0; c < flat.cols; ++c) {
        if (!keep[static_cast<std::size_t>(l[c])]) m[c] = 0;
        n0 += m[c] != 0;
      }
    }
  }
  ink.ink_fraction = n0 / static_cast<double>(gray.total());
  // Lines or areas: what survives an opening with a disc of 1/60 of the longer side (5 px at
  // 300 px). Lines up to about 4 px wide there vanish; an area, or a line so wide that its
  // outline is the better drawing, stays.
  ink.wide_px = std::max(5, (longer / 60) | 1);
  if (n0 > 0) {
    cv::Mat opened;
    cv::morphologyEx(ink.mask, opened, cv::MORPH_OPEN,
                     cv::getStructuringElement(cv::MORPH_ELLIPSE, {ink.wide_px, ink.wide_px}));
    ink.wide_share = cv::countNonZero(opened) / n0;
  }
  return ink;
}

double ink_width_px(const cv::Mat& ink, const cv::Mat& skeleton) {
  // On the ink's centreline a pixel's distance d to the paper is about half the line's width
  // plus half a pixel: a line of w whole pixels has d = (w + 1) / 2 for odd w and w / 2 for
  // even w, so 2d − 0.5 is off by half a pixel either way. The median over the centreline.
  cv::Mat dist;
  cv::distanceTransform(ink, dist, cv::DIST_L2, cv::DIST_MASK_PRECISE);
  std::vector<float> w;
  for (int r = 0; r < skeleton.rows; ++r) {
    const std::uint8_t* sk = skeleton.ptr<std::uint8_t>(r);
    const float* d = dist.ptr<float>(r);
    for (int c = 0; c < skeleton.cols; ++c)
      if (sk[c]) w.push_back(2 * d[c] - 0.5f);
  }
  if (w.empty()) return 1.0;
  std::nth_element(w.begin(), w.begin() + static_cast<std::ptrdiff_t>(w.size() / 2), w.end());
  return std::max(1.0f, w[w.size() / 2]);
}

bool looks_like_line_art(const Ink& ink, std::string* why) {
  using R = ModeRule;
  char buf[256];
  bool yes = false;
  if (ink.ink_fraction < R::kMinInk || ink.ink_fraction > R::kMaxInk) {
    std::snprintf(buf, sizeof buf, "ink covers %.1f %% of the picture (line art: %.1f-%.0f %%)",
                  100 * ink.ink_fraction, 100 * R::kMinInk, 100 * R::kMaxInk);
  } else if (ink.contrast < R::kMinContrast) {
    std::snprintf(buf, sizeof buf, "the ink is faint (contrast %.0f < %.0f)", ink.contrast,
                  R::kMinContrast);
  } else if (ink.wide_share > R::kMaxWideShare) {
    std::snprintf(buf, sizeof buf,
                  "%.0f %% of the ink is areas wider than %d px, not lines (line art: <= %.0f %%)",
                  100 * ink.wide_share, ink.wide_px, 100 * R::kMaxWideShare);
  } else {
    yes = true;
    std::snprintf(buf, sizeof buf,
                  "line art: ink %.1f %% of the picture, contrast %.0f, %.0f %% of it wider than "
                  "%d px",
                  100 * ink.ink_fraction, ink.contrast, 100 * ink.wide_share, ink.wide_px);
  }
  if (why) *why = buf;
  return yes;
}

bool looks_like_bold_line_art(const Ink& ink, std::string* why) {
  using R = ModeRule;
  const bool yes = ink.ink_fraction >= R::kMinInk && ink.ink_fraction <= R::kMaxInk &&
                   ink.wide_share > R::kMaxWideShare && ink.contrast >= kMinBoldContrast &&
                   ink.two_tone_share >= kMinTwoToneShare;
  if (why && yes) {
    char buf[160];
    std::snprintf(buf, sizeof buf,
                  "bold line art: contrast %.0f >= %.0f, %.0f %% of it in two tones", ink.contrast,
                  kMinBoldContrast, 100 * ink.two_tone_share);
    *why = buf;
  }
  return yes;
}

}  // namespace sketchbot::vision
