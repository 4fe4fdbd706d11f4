// The salient lines of a picture (FDoG/XDoG along the flow, thinned and traced), finer inside
// faces: the lines a portrait draws before its tone (tone.hpp).
#include <algorithm>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/tone.hpp"
#include "tone_detail.hpp"

namespace sketchbot::vision {

using detail::face_weight;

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
