// What a preparation is measured by: how much of the lines its strokes cover, and how much
// of its pen-down length runs beside another pass (prepare.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/prepare.hpp"

namespace sketchbot::vision {

double edge_coverage(const Prepared& p, int radius_px) {
  const cv::Mat& edges = p.edges.mask;
  if (edges.empty() || p.edges.pixels == 0) return 0;
  cv::Mat drawn(edges.size(), CV_8UC1, cv::Scalar(0));
  constexpr int kShift = 4;  // sixteenths of a pixel
  std::vector<cv::Point> pts;
  for (const Polyline& l : p.strokes) {
    pts.clear();
    for (const cv::Point2d& q : l.points) {
      // Back into the image: pixel centres at integer + 0.5, cv's at integers.
      const double u = (q.x - p.map.x0) / p.map.sx - 0.5;
      const double v = (q.y - p.map.y0) / p.map.sy - 0.5;
      pts.emplace_back(static_cast<int>(std::lround(u * (1 << kShift))),
                       static_cast<int>(std::lround(v * (1 << kShift))));
    }
    cv::polylines(drawn, pts, false, cv::Scalar(255), 1, cv::LINE_8, kShift);
  }
  if (radius_px > 0) {
    cv::dilate(drawn, drawn,
               cv::getStructuringElement(cv::MORPH_RECT, {2 * radius_px + 1, 2 * radius_px + 1}));
  }
  cv::Mat hit;
  cv::bitwise_and(edges, drawn, hit);
  return static_cast<double>(cv::countNonZero(hit)) / p.edges.pixels;
}

double side_by_side_length(const Prepared& p, double within_px) {
  struct Sample {
    cv::Point2d at, dir;
    std::size_t stroke;
    double arc, stroke_length;
    bool closed;
  };
  std::vector<Sample> samples;
  constexpr double kStep = 0.5;
  for (std::size_t k = 0; k < p.strokes.size(); ++k) {
    const Polyline& l = p.strokes[k];
    std::vector<cv::Point2d> q;
    for (const cv::Point2d& t : l.points)
      q.emplace_back((t.x - p.map.x0) / p.map.sx, (t.y - p.map.y0) / p.map.sy);
    double total = 0;
    for (std::size_t i = 1; i < q.size(); ++i) total += cv::norm(q[i] - q[i - 1]);
    double arc = 0, next = 0.5 * kStep;
    for (std::size_t i = 1; i < q.size(); ++i) {
      const cv::Point2d d = q[i] - q[i - 1];
      const double len = cv::norm(d);
      if (len <= 0) continue;
      while (next <= arc + len) {
        samples.push_back({q[i - 1] + d * ((next - arc) / len), d / len, k, next, total, l.closed});
        next += kStep;
      }
      arc += len;
    }
  }
  if (samples.empty() || !(within_px > 0)) return 0;
  // A grid of cells within_px wide: partners are in the 3×3 cells around a sample.
  const double cell = within_px;
  auto key = [&](const cv::Point2d& a) {
    return std::pair<long, long>(static_cast<long>(std::floor(a.x / cell)),
                                 static_cast<long>(std::floor(a.y / cell)));
  };
  std::vector<std::size_t> order(samples.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
    return key(samples[a].at) != key(samples[b].at) ? key(samples[a].at) < key(samples[b].at)
                                                    : a < b;
  });
  std::vector<std::pair<long, long>> keys(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) keys[i] = key(samples[order[i]].at);
  const double cos_max = std::cos(25.0 * M_PI / 180.0);
  std::vector<std::uint8_t> flag(samples.size(), 0);
  for (std::size_t si = 0; si < samples.size(); ++si) {
    const Sample& s = samples[si];
    const auto [cx, cy] = key(s.at);
    bool found = false;
    for (long dx = -1; dx <= 1 && !found; ++dx) {
      for (long dy = -1; dy <= 1 && !found; ++dy) {
        const std::pair<long, long> c(cx + dx, cy + dy);
        auto it = std::lower_bound(keys.begin(), keys.end(), c);
        for (; it != keys.end() && *it == c && !found; ++it) {
          const Sample& o = samples[order[static_cast<std::size_t>(it - keys.begin())]];
          // Across the line, not along it: a retraced pass's own samples a little further on
          // are on top, not beside.
          const cv::Point2d rel = o.at - s.at;
          const double across = std::abs(rel.x * s.dir.y - rel.y * s.dir.x);
          if (across <= 0.75 || across > within_px || std::abs(rel.dot(s.dir)) > within_px)
            continue;
          if (std::abs(o.dir.dot(s.dir)) < cos_max) continue;
          if (o.stroke == s.stroke) {
            double along = std::abs(o.arc - s.arc);
            if (s.closed) along = std::min(along, s.stroke_length - along);
            if (along <= 3 * within_px) continue;
          }
          found = true;
        }
      }
    }
    flag[si] = found;
  }
  // Only runs at least 3 × within_px long along a stroke: lines that merely pass close (a
  // crossing, a small window's panes) are the picture, not a second pass.
  std::size_t beside = 0;
  for (std::size_t i = 0; i < samples.size();) {
    std::size_t j = i;
    while (j < samples.size() && flag[j] == flag[i] && samples[j].stroke == samples[i].stroke) ++j;
    if (flag[i] && static_cast<double>(j - i) * kStep >= 3 * within_px) beside += j - i;
    i = j;
  }
  return static_cast<double>(beside) * kStep * p.map.scale_x();
}

}  // namespace sketchbot::vision
