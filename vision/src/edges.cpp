#include "sketchbot/vision/edges.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <vector>

namespace sketchbot::vision {

Result<> check(const EdgeOptions& o) {
  if (!(o.blur_sigma_px >= 0) || o.blur_sigma_px > 50)
    return fail("blur sigma must be in [0, 50] px");
  if (!(o.low >= 0) || !(o.high >= 0)) return fail("Canny thresholds must be >= 0");
  if ((o.low > 0) != (o.high > 0))
    return fail("give both Canny thresholds, or neither (automatic)");
  if (o.low > o.high) return fail("the low Canny threshold must not exceed the high one");
  if (!(o.auto_percentile > 0 && o.auto_percentile < 1))
    return fail("the percentile must be in (0, 1)");
  if (!(o.auto_low_ratio > 0 && o.auto_low_ratio <= 1))
    return fail("the low ratio must be in (0, 1]");
  if (!(o.auto_min_high >= 0)) return fail("the minimum high threshold must be >= 0");
  return ok();
}

Edges detect_edges(const cv::Mat& gray, const EdgeOptions& o) {
  CV_Assert(gray.type() == CV_8UC1);
  cv::Mat blurred;
  if (o.blur_sigma_px > 0) {
    // Kernel to ±3σ, odd.
    const int k = 2 * static_cast<int>(std::ceil(3 * o.blur_sigma_px)) + 1;
    cv::GaussianBlur(gray, blurred, cv::Size(k, k), o.blur_sigma_px, o.blur_sigma_px,
                     cv::BORDER_REPLICATE);
  } else {
    blurred = gray;
  }
  cv::Mat dx, dy;
  cv::Sobel(blurred, dx, CV_16S, 1, 0, 3, 1, 0, cv::BORDER_REPLICATE);
  cv::Sobel(blurred, dy, CV_16S, 0, 1, 3, 1, 0, cv::BORDER_REPLICATE);

  Edges out;
  out.low = o.low;
  out.high = o.high;
  if (o.high <= 0) {
    // Histogram of the L2 magnitude in unit bins (a 3x3 Sobel of 8-bit data stays under 1443).
    constexpr int kBins = 1444;
    std::array<int, kBins> hist{};
    for (int r = 0; r < dx.rows; ++r) {
      const short* px = dx.ptr<short>(r);
      const short* py = dy.ptr<short>(r);
      for (int c = 0; c < dx.cols; ++c) {
        const double m = std::sqrt(double(px[c]) * px[c] + double(py[c]) * py[c]);
        ++hist[static_cast<std::size_t>(std::min(kBins - 1, static_cast<int>(m)))];
      }
    }
    const double total = static_cast<double>(dx.total());
    double seen = 0;
    int bin = 0;
    for (; bin < kBins; ++bin) {
      seen += hist[static_cast<std::size_t>(bin)];
      if (seen >= o.auto_percentile * total) break;
    }
    out.high = std::max(o.auto_min_high, static_cast<double>(bin + 1));
    out.low = o.auto_low_ratio * out.high;
  }
  cv::Canny(dx, dy, out.mask, out.low, out.high, /*L2gradient=*/true);
  out.pixels = cv::countNonZero(out.mask);
  return out;
}

}  // namespace sketchbot::vision
