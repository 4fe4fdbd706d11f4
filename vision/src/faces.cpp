#include "sketchbot/vision/faces.hpp"

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

namespace sketchbot::vision {

namespace {
constexpr const char* kFrontal = "lbpcascade_frontalface_improved.xml";
constexpr const char* kProfile = "lbpcascade_profileface.xml";
}  // namespace

Result<std::string> find_cascade_folder(const char* env, const std::vector<std::string>& dirs,
                                        const char* file, const std::string& what) {
  std::vector<std::string> all;
  if (const char* e = std::getenv(env); e && *e) all.emplace_back(e);
  all.insert(all.end(), dirs.begin(), dirs.end());
  std::string looked;
  for (const std::string& d : all) {
    std::error_code ec;
    if (std::filesystem::is_regular_file(std::filesystem::path(d) / file, ec)) return d;
    looked += (looked.empty() ? "" : ", ") + d;
  }
  return fail(what + " (" + file + ") are not in " + looked +
              ": install Debian's opencv-data, or set " + env + " to their folder");
}

Result<std::string> find_cascades() {
  return find_cascade_folder("SKETCHBOT_CASCADES",
                             {"/usr/share/opencv4/lbpcascades", "/usr/share/opencv/lbpcascades"},
                             kFrontal, "the face cascades");
}

Result<cv::CascadeClassifier> load_cascade(const std::string& dir, const char* name) {
  const std::string path = (std::filesystem::path(dir) / name).string();
  try {
    cv::CascadeClassifier c;
    if (!c.load(path) || c.empty()) return fail(path + ": not a cascade OpenCV can read");
    return c;
  } catch (const cv::Exception& e) {
    return fail(path + ": " + e.what());
  }
}

namespace {

double overlap(const cv::Rect& a, const cv::Rect& b) {
  const double i = (a & b).area();
  return i / std::min(a.area(), b.area());
}

}  // namespace

double Face::eye_distance_px() const {
  if (landmarks.size() != 68) return 0;
  cv::Point2f right(0, 0), left(0, 0);
  for (int k = 36; k <= 41; ++k) right += landmarks[static_cast<std::size_t>(k)] / 6.0f;
  for (int k = 42; k <= 47; ++k) left += landmarks[static_cast<std::size_t>(k)] / 6.0f;
  return std::hypot(left.x - right.x, left.y - right.y);
}

Face Face::mapped(double s, cv::Point2d offset) const {
  Face f = *this;
  const auto at = [&](double v, double o) { return static_cast<int>(std::lround(v * s - o)); };
  const int x0 = at(box.x, offset.x), y0 = at(box.y, offset.y);
  f.box =
      cv::Rect(x0, y0, at(box.x + box.width, offset.x) - x0, at(box.y + box.height, offset.y) - y0);
  for (cv::Point2f& p : f.landmarks)
    p = cv::Point2f(static_cast<float>(p.x * s - offset.x), static_cast<float>(p.y * s - offset.y));
  return f;
}

Result<FaceSearch> detect_faces(const cv::Mat& gray, const FaceOptions& o) {
  if (gray.empty() || gray.type() != CV_8UC1) return fail("faces: not an 8-bit grey picture");
  if (o.finder == FaceFinder::landmarks) return find_faces_with_landmarks(gray, o);
  auto dir = find_cascades();
  if (!dir) return Error{dir.error()};
  FaceSearch out;
  out.source = "cascades from " + *dir;
  cv::Mat eq;
  cv::equalizeHist(gray, eq);
  const int side = std::max(12, static_cast<int>(o.min_size * std::min(gray.cols, gray.rows)));
  try {
    auto add = [&](const cv::Rect& r, const char* kind) {
      for (Face& f : out.faces)
        if (overlap(f.box, r) > 0.4) {
          if (r.area() > f.box.area() && f.kind == kind) f.box = r;
          return;
        }
      Face f;
      f.box = r;
      f.kind = kind;
      out.faces.push_back(std::move(f));
    };
    auto frontal = load_cascade(*dir, kFrontal);
    if (!frontal) return Error{frontal.error()};
    std::vector<cv::Rect> found;
    frontal->detectMultiScale(eq, found, 1.15, 4, 0, {side, side});
    for (const cv::Rect& r : found) add(r, "frontal");
    if (o.profile) {
      auto profile = load_cascade(*dir, kProfile);
      if (!profile) return Error{profile.error()};
      found.clear();
      profile->detectMultiScale(eq, found, 1.1, 5, 0, {side, side});
      for (const cv::Rect& r : found) add(r, "profile");
      cv::Mat flipped;
      cv::flip(eq, flipped, 1);
      found.clear();
      profile->detectMultiScale(flipped, found, 1.1, 5, 0, {side, side});
      for (const cv::Rect& r : found)
        add({gray.cols - r.x - r.width, r.y, r.width, r.height}, "profile");
    }
  } catch (const cv::Exception& e) {
    return fail(std::string("faces: ") + e.what());
  }
  return out;
}

}  // namespace sketchbot::vision
