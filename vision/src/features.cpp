#include "sketchbot/vision/features.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/tone_check.hpp"

namespace sketchbot::vision {

namespace {

using P = cv::Point2d;

P at(const Face& f, int k) {
  const cv::Point2f& p = f.landmarks[static_cast<std::size_t>(k)];
  return {p.x, p.y};
}

double dist(P a, P b) {
  return std::hypot(a.x - b.x, a.y - b.y);
}

std::vector<P> part(const Face& f, int first, int last) {
  std::vector<P> v;
  for (int k = first; k <= last; ++k) v.push_back(at(f, k));
  return v;
}

P mean(const std::vector<P>& v) {
  P m(0, 0);
  for (const P& p : v) m += p;
  return m * (1.0 / static_cast<double>(v.size()));
}

// An eye's opening height: the mean of its two upper-to-lower lid distances.
double opening(const Face& f, int first) {
  return 0.5 *
         (dist(at(f, first + 1), at(f, first + 5)) + dist(at(f, first + 2), at(f, first + 4)));
}

Polyline circle(P c, double r, double step) {
  Polyline out;
  out.closed = true;
  const int m = std::max(8, static_cast<int>(std::ceil(2 * M_PI * r / step)));
  for (int j = 0; j <= m; ++j) {
    const double a = 2 * M_PI * j / m;
    out.points.emplace_back(c.x + r * std::cos(a), c.y + r * std::sin(a));
  }
  return out;
}

}  // namespace

Polyline smooth_curve(const std::vector<cv::Point2d>& pts, bool closed, double step) {
  Polyline out;
  out.closed = closed;
  const std::size_t n = pts.size();
  if (n < 2) return out;
  auto point = [&](long i) -> P {
    if (closed) return pts[static_cast<std::size_t>((i % long(n) + long(n)) % long(n))];
    return pts[static_cast<std::size_t>(std::clamp(i, 0L, long(n) - 1))];
  };
  const long segs = closed ? long(n) : long(n) - 1;
  for (long i = 0; i < segs; ++i) {
    const P p0 = point(i - 1), p1 = point(i), p2 = point(i + 1), p3 = point(i + 2);
    // Knot intervals by the square root of the chord (centripetal): no loops or cusps.
    auto knot = [](P a, P b) { return std::max(1e-6, std::sqrt(dist(a, b))); };
    const double t0 = 0, t1 = t0 + knot(p0, p1), t2 = t1 + knot(p1, p2), t3 = t2 + knot(p2, p3);
    const int m = std::max(1, static_cast<int>(std::ceil(dist(p1, p2) / step)));
    for (int j = 0; j < m; ++j) {
      const double t = t1 + (t2 - t1) * j / m;
      const P a1 = p0 * ((t1 - t) / (t1 - t0)) + p1 * ((t - t0) / (t1 - t0));
      const P a2 = p1 * ((t2 - t) / (t2 - t1)) + p2 * ((t - t1) / (t2 - t1));
      const P a3 = p2 * ((t3 - t) / (t3 - t2)) + p3 * ((t - t2) / (t3 - t2));
      const P b1 = a1 * ((t2 - t) / (t2 - t0)) + a2 * ((t - t0) / (t2 - t0));
      const P b2 = a2 * ((t3 - t) / (t3 - t1)) + a3 * ((t - t1) / (t3 - t1));
      out.points.push_back(b1 * ((t2 - t) / (t2 - t1)) + b2 * ((t - t1) / (t2 - t1)));
    }
  }
  out.points.push_back(closed ? out.points.front() : pts.back());
  return out;
}

const char* to_string(FeatureDetail d) {
  switch (d) {
    case FeatureDetail::full:
      return "full";
    case FeatureDetail::reduced:
      return "reduced";
    case FeatureDetail::least:
      return "least";
  }
  return "?";
}

Polylines feature_lines(const std::vector<Face>& faces, double pen_px, FeatureStats* stats,
                        FeatureDetail detail) {
  Polylines out;
  FeatureStats st;
  constexpr double kStep = 0.5;
  for (const Face& f : faces) {
    if (f.landmarks.size() != 68) continue;
    ++st.faces;
    const bool small = f.eye_distance_px() < 6 * pen_px;
    auto add = [&](int first, int last, bool closed) {
      out.push_back(smooth_curve(part(f, first, last), closed, kStep));
    };
    // The jaw, on a face seen from the front: turned further (the nose tip more than 0.3 eye
    // distances off the eyes' middle, about 20 degrees), the model's jaw runs across the cheek.
    const P eyes_mid = (mean(part(f, 36, 41)) + mean(part(f, 42, 47))) * 0.5;
    const double turn = std::abs(at(f, 30).x - eyes_mid.x) / std::max(1.0, f.eye_distance_px());
    if (turn <= 0.3) add(0, 16, false);
    if (detail != FeatureDetail::least) {
      add(17, 21, false);  // the brows
      add(22, 26, false);
    }
    add(36, 41, true);  // the eye openings
    add(42, 47, true);
    if (small) continue;
    // The lips' parting: the inner upper lip (60-64) when the mouth is closed, the inner loop
    // when it is open by more than a pen.
    const auto parting = [&] {
      if (dist(at(f, 62), at(f, 66)) > pen_px)
        add(60, 67, true);
      else
        add(60, 64, false);
    };
    if (detail != FeatureDetail::full) {
      parting();
      continue;
    }
    add(27, 30, false);  // the nose bridge
    add(31, 35, false);  // the nostrils' line
    add(48, 59, true);   // the lips
    parting();
    for (int eye : {36, 42}) {
      const double h = opening(f, eye);
      if (h < 3 * pen_px) continue;
      out.push_back(circle(mean(part(f, eye, eye + 5)), 0.42 * h, kStep));
    }
  }
  for (const Polyline& l : out) st.length_px += l.length();
  st.lines = static_cast<int>(out.size());
  if (stats) *stats = st;
  return out;
}

Polylines keep_off(const Polylines& lines, const Polylines& keep, double margin_px, cv::Size size,
                   double min_px) {
  if (keep.empty() || lines.empty()) return lines;
  cv::Mat mask(size, CV_8UC1, cv::Scalar(0));
  const int thick = std::max(1, static_cast<int>(std::lround(2 * margin_px)));
  for (const Polyline& l : keep) {
    std::vector<cv::Point> pts;
    for (const P& p : l.points)
      pts.emplace_back(static_cast<int>(std::lround(p.x)), static_cast<int>(std::lround(p.y)));
    cv::polylines(mask, pts, false, cv::Scalar(255), thick, cv::LINE_8);
  }
  auto blocked = [&](P p) {
    const int x = static_cast<int>(std::lround(p.x)), y = static_cast<int>(std::lround(p.y));
    return x >= 0 && y >= 0 && x < size.width && y < size.height &&
           mask.at<unsigned char>(y, x) != 0;
  };
  Polylines out;
  for (const Polyline& l : lines) {
    Polyline cur;
    P last;  // the last free point visited
    bool cut = false;
    auto flush = [&] {
      if (cur.points.size() >= 2 && cur.length() >= min_px) out.push_back(std::move(cur));
      cur = Polyline{};
    };
    // Each vertex, and every half pixel between them: a piece ends at the last free point
    // before a blocked one and starts again at the first free one after it.
    auto visit = [&](P q, bool vertex) {
      if (blocked(q)) {
        cut = true;
        if (!cur.points.empty()) {
          if (cur.points.back() != last) cur.points.push_back(last);
          flush();
        }
        return;
      }
      if (cur.points.empty() || vertex) cur.points.push_back(q);
      last = q;
    };
    for (std::size_t i = 0; i < l.points.size(); ++i) {
      if (i > 0) {
        const P a = l.points[i - 1], b = l.points[i];
        const int m = std::max(1, static_cast<int>(std::ceil(dist(a, b) / 0.5)));
        for (int k = 1; k < m; ++k) visit(a + (b - a) * (static_cast<double>(k) / m), false);
      }
      visit(l.points[i], true);
    }
    if (!cut) cur.closed = l.closed;  // a loop left whole stays a loop
    flush();
  }
  return out;
}

cv::Mat seen_drawing(const Polylines& strokes, const kinematics::ImageToTable& map, cv::Size image,
                     double pen_width_m) {
  constexpr double kPxPerMm = 6, kBlurMm = 0.5;
  const cv::Mat cover = render_cover(strokes, map, image, pen_width_m, kPxPerMm);
  cv::Mat drawing;
  cv::Mat(1.0 - cover).convertTo(drawing, CV_8UC1, 255.0);
  cv::GaussianBlur(drawing, drawing, cv::Size(), kBlurMm * kPxPerMm);
  return drawing;
}

Result<FaceReadCheck> check_faces_read(const Polylines& strokes,
                                       const kinematics::ImageToTable& map, cv::Size image,
                                       const std::vector<Face>& faces, double pen_width_m) {
  const auto t0 = std::chrono::steady_clock::now();
  FaceReadCheck out;
  if (faces.empty()) return out;
  const cv::Mat drawing = seen_drawing(strokes, map, image, pen_width_m);
  // The drawing's pixels per picture pixel (the cover spans the picture's box).
  const double sx = static_cast<double>(drawing.cols) / image.width;
  const double sy = static_cast<double>(drawing.rows) / image.height;
  const double s = 0.5 * (sx + sy);
  FaceOptions fo;
  double smallest = 1e9;
  for (const Face& f : faces)
    if (f.eye_distance_px() > 0) smallest = std::min(smallest, f.eye_distance_px() * s);
  fo.min_eye_distance_px = smallest < 1e9 ? std::max(8.0, 0.6 * smallest) : 15;
  auto found = detect_faces(drawing, fo);
  if (!found) return Error{found.error()};
  for (const Face& f : faces) {
    FaceRead r;
    r.box = f.box;
    const Face want = f.mapped(s);
    for (const Face& g : found->faces) {
      const double overlap =
          static_cast<double>((want.box & g.box).area()) / std::min(want.box.area(), g.box.area());
      if (overlap < 0.5) continue;
      r.read = true;
      if (want.landmarks.size() == 68 && g.landmarks.size() == 68 && want.eye_distance_px() > 0) {
        double sum = 0;
        for (std::size_t k = 0; k < 68; ++k)
          sum += std::hypot(want.landmarks[k].x - g.landmarks[k].x,
                            want.landmarks[k].y - g.landmarks[k].y);
        r.landmark_error = sum / 68 / want.eye_distance_px();
      }
      break;
    }
    out.read += r.read ? 1 : 0;
    out.faces.push_back(r);
  }
  out.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace sketchbot::vision
