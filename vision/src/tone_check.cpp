#include "sketchbot/vision/tone_check.hpp"

#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "codecs.hpp"

namespace sketchbot::vision {

namespace {
cv::Size box_size(cv::Size image, const kinematics::ImageToTable& map, double px_per_m) {
  return {std::max(1, static_cast<int>(std::lround(image.width * map.scale_x() * px_per_m))),
          std::max(1, static_cast<int>(std::lround(image.height * map.scale_y() * px_per_m)))};
}
}  // namespace

cv::Mat render_cover(const Polylines& strokes, const kinematics::ImageToTable& map, cv::Size image,
                     double pen_width_m, double px_per_mm) {
  const cv::Size size = box_size(image, map, px_per_mm * 1e3);
  cv::Mat ink(size, CV_8UC1, cv::Scalar(0));
  const double kx = static_cast<double>(size.width) / image.width;
  const double ky = static_cast<double>(size.height) / image.height;
  constexpr int kShift = 4;
  constexpr double kOne = 1 << kShift;
  // Each piece a rectangle as wide as the pen, each joint a disc: OpenCV's thick polylines
  // come out about one pixel wider than asked (and only in odd widths), and its anti-aliased
  // polygons 1.4 px wider (measured on long lines), so the polygons are drawn that much
  // narrower.
  const double w = std::max(0.5, pen_width_m * 1e3 * px_per_mm - 1.4);
  auto at = [&](const cv::Point2d& q) {
    return cv::Point2d((q.x - map.x0) / map.sx * kx, (q.y - map.y0) / map.sy * ky);
  };
  auto fixed = [&](const cv::Point2d& p) {
    return cv::Point(static_cast<int>(std::lround(p.x * kOne)),
                     static_cast<int>(std::lround(p.y * kOne)));
  };
  for (const Polyline& l : strokes) {
    for (std::size_t i = 0; i < l.points.size(); ++i) {
      const cv::Point2d b = at(l.points[i]);
      if (i > 0 && i + 1 < l.points.size())
        cv::circle(ink, fixed(b), static_cast<int>(std::lround(0.5 * w * kOne)), cv::Scalar(255),
                   cv::FILLED, cv::LINE_AA, kShift);
      if (i == 0) continue;
      const cv::Point2d a = at(l.points[i - 1]), d = b - a;
      const double len = cv::norm(d);
      if (len <= 1e-9) continue;
      const cv::Point2d n(-d.y / len * 0.5 * w, d.x / len * 0.5 * w);
      const cv::Point quad[4] = {fixed(a + n), fixed(b + n), fixed(b - n), fixed(a - n)};
      cv::fillConvexPoly(ink, quad, 4, cv::Scalar(255), cv::LINE_AA, kShift);
    }
  }
  cv::Mat cover;
  ink.convertTo(cover, CV_32F, 1.0 / 255.0);
  return cover;
}

ToneScore compare_tones(const cv::Mat& a, const cv::Mat& b, const cv::Rect& roi) {
  ToneScore s;
  const cv::Mat x = a(roi), y = b(roi);
  s.picture_dark = 1 - cv::mean(x)[0];
  s.drawing_dark = 1 - cv::mean(y)[0];
  // Pearson's correlation.
  cv::Scalar mx, sx, my, sy;
  cv::meanStdDev(x, mx, sx);
  cv::meanStdDev(y, my, sy);
  const double cov = cv::mean((x - mx[0]).mul(y - my[0]))[0];
  s.corr = sx[0] > 1e-9 && sy[0] > 1e-9 ? cov / (sx[0] * sy[0]) : 0.0;
  // SSIM with the usual Gaussian window over the whole images, averaged inside roi.
  constexpr double c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
  auto g = [](const cv::Mat& m) {
    cv::Mat o;
    cv::GaussianBlur(m, o, {11, 11}, 1.5, 1.5, cv::BORDER_REFLECT);
    return o;
  };
  const cv::Mat mu_a = g(a), mu_b = g(b);
  const cv::Mat aa = g(a.mul(a)) - mu_a.mul(mu_a), bb = g(b.mul(b)) - mu_b.mul(mu_b);
  const cv::Mat ab = g(a.mul(b)) - mu_a.mul(mu_b);
  cv::Mat num = (2 * mu_a.mul(mu_b) + c1).mul(2 * ab + c2);
  cv::Mat den = (mu_a.mul(mu_a) + mu_b.mul(mu_b) + c1).mul(aa + bb + c2);
  cv::Mat map;
  cv::divide(num, den, map);
  s.ssim = cv::mean(map(roi))[0];
  return s;
}

ToneCheck tone_check(const cv::Mat& gray, const Polylines& strokes,
                     const kinematics::ImageToTable& map, const std::vector<cv::Rect>& boxes,
                     const ViewOptions& o) {
  const cv::Size image = gray.size();
  const cv::Size grid = box_size(image, map, 1.0 / o.grid_m);
  cv::Mat cover = render_cover(strokes, map, image, o.pen_width_m, o.render_px_per_mm);
  cv::Mat drawn;
  cv::resize(cover, drawn, grid, 0, 0, cv::INTER_AREA);
  drawn = 1.0 - drawn;
  cv::Mat pic;
  gray.convertTo(pic, CV_32F, 1.0 / 255.0);
  cv::resize(pic, pic, grid, 0, 0, grid.width < image.width ? cv::INTER_AREA : cv::INTER_LINEAR);
  const double sigma = o.blur_m / o.grid_m;
  if (sigma > 0.1) {
    cv::GaussianBlur(drawn, drawn, {0, 0}, sigma, sigma, cv::BORDER_REFLECT);
    cv::GaussianBlur(pic, pic, {0, 0}, sigma, sigma, cv::BORDER_REFLECT);
  }
  ToneCheck out;
  out.whole = compare_tones(pic, drawn, cv::Rect(0, 0, grid.width, grid.height));
  const double kx = static_cast<double>(grid.width) / image.width;
  const double ky = static_cast<double>(grid.height) / image.height;
  for (const cv::Rect& b : boxes) {
    cv::Rect r(static_cast<int>(std::floor(b.x * kx)), static_cast<int>(std::floor(b.y * ky)),
               static_cast<int>(std::ceil(b.width * kx)),
               static_cast<int>(std::ceil(b.height * ky)));
    r &= cv::Rect(0, 0, grid.width, grid.height);
    out.boxes.push_back(r.area() > 4 ? compare_tones(pic, drawn, r) : ToneScore{});
  }
  return out;
}

std::string preview_png(const cv::Mat& gray, const Polylines& strokes,
                        const kinematics::ImageToTable& map, double pen_width_m, double px_per_mm) {
  const cv::Size image = gray.size();
  cv::Mat cover = render_cover(strokes, map, image, pen_width_m, px_per_mm);
  const cv::Size size = cover.size();
  cv::Mat pic;
  cv::resize(gray, pic, size, 0, 0, size.width < image.width ? cv::INTER_AREA : cv::INTER_LINEAR);
  constexpr int kGap = 16;
  cv::Mat canvas(size.height + 2 * kGap, 2 * size.width + 3 * kGap, CV_8UC1, cv::Scalar(235));
  pic.copyTo(canvas(cv::Rect(kGap, kGap, size.width, size.height)));
  cv::Mat paper;
  cv::Mat(cover * -255.0 + 255.0).convertTo(paper, CV_8U);
  paper.copyTo(canvas(cv::Rect(2 * kGap + size.width, kGap, size.width, size.height)));
  cv::Mat bgr;
  cv::cvtColor(canvas, bgr, cv::COLOR_GRAY2BGR);
  return codecs::encode_png(bgr);
}

}  // namespace sketchbot::vision
