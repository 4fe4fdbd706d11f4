// The landmark face finder (faces.hpp): dlib's HOG face detector, which dlib builds in, and its
// 68-point shape predictor from Debian's libdlib-data. Its own file: dlib's templates take most
// of vision's compile time, and nothing else includes them.
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/faces.hpp"

#if SKETCHBOT_HAVE_DLIB
#include <dlib/image_processing.h>
#include <dlib/image_processing/frontal_face_detector.h>
#include <dlib/opencv/cv_image.h>
#endif

namespace sketchbot::vision {

namespace {

constexpr const char* kModel = "shape_predictor_68_face_landmarks.dat";

// The detector's window is 80 pixels; a face that fills it has its eyes about 34 pixels apart
// (hopper.jpg: a 126-pixel box, eyes 56 apart).
constexpr double kWindowEyePx = 34;
// The search picture's largest area (the source enlarged for small faces, or reduced):
// 6 Mpx takes about 1 s on one core.
constexpr double kMaxSearchPixels = 6e6;

}  // namespace

Result<std::string> find_landmark_model() {
  std::vector<std::string> dirs;
  if (const char* env = std::getenv("SKETCHBOT_DLIB_MODELS"); env != nullptr && *env != '\0')
    dirs.emplace_back(env);
  dirs.emplace_back("/usr/share/dlib");
  std::string looked;
  for (const std::string& d : dirs) {
    const std::filesystem::path p = std::filesystem::path(d) / kModel;
    std::error_code ec;
    if (std::filesystem::is_regular_file(p, ec)) return p.string();
    looked += (looked.empty() ? "" : " or ") + d;
  }
  return fail(std::string("the face landmark model (") + kModel + ") is not in " + looked +
              ": install Debian's libdlib-data (apt-get install libdlib-data), or set "
              "SKETCHBOT_DLIB_MODELS to the folder that has it");
}

#if SKETCHBOT_HAVE_DLIB

namespace {

// The detector and the model, loaded once per process (the model's 100 MB take about 1 s).
struct Finder {
  dlib::frontal_face_detector detector = dlib::get_frontal_face_detector();
  dlib::shape_predictor shapes;
  std::string model;
};

Result<Finder*> finder(const std::string& asked) {
  static std::mutex m;
  static std::unique_ptr<Finder> f;
  const std::lock_guard<std::mutex> lock(m);
  std::string path = asked;
  if (path.empty()) {
    auto found = find_landmark_model();
    if (!found) return Error{found.error()};
    path = *found;
  }
  if (f && f->model == path) return f.get();
  std::error_code ec;
  if (!std::filesystem::is_regular_file(path, ec))
    return fail(path + ": the face landmark model (" + kModel +
                ") is not there: install Debian's libdlib-data (apt-get install libdlib-data)");
  auto made = std::make_unique<Finder>();
  try {
    dlib::deserialize(path) >> made->shapes;
  } catch (const std::exception& e) {
    return fail(path + ": not a dlib shape predictor: " + e.what());
  }
  if (made->shapes.num_parts() != 68)
    return fail(path + ": a shape predictor of " + std::to_string(made->shapes.num_parts()) +
                " points, not 68");
  made->model = path;
  f = std::move(made);
  return f.get();
}

}  // namespace

Result<FaceSearch> find_faces_with_landmarks(const cv::Mat& gray, const FaceOptions& o) {
  auto fd = finder(o.landmark_model);
  if (!fd) return Error{fd.error()};
  Finder& find = **fd;
  // Enlarged until a face with its eyes min_eye_distance_px apart fills the detector's window,
  // within the search's largest area.
  double s = std::max(1.0, kWindowEyePx / o.min_eye_distance_px);
  const double area = static_cast<double>(gray.cols) * gray.rows;
  s = std::min(s, std::sqrt(kMaxSearchPixels / area));
  cv::Mat search = gray;
  if (std::abs(s - 1) > 1e-3)
    cv::resize(gray, search, cv::Size(), s, s, s > 1 ? cv::INTER_LINEAR : cv::INTER_AREA);
  const dlib::cv_image<unsigned char> img(search);
  std::vector<dlib::rect_detection> dets;
  try {
    find.detector(img, dets, o.min_score);
  } catch (const std::exception& e) {
    return fail(std::string("faces: ") + e.what());
  }
  FaceSearch out;
  out.source = "dlib HOG detector and 68 landmarks (" + find.model + ")";
  for (const dlib::rect_detection& d : dets) {
    const dlib::full_object_detection shape = find.shapes(img, d.rect);
    Face f;
    f.kind = "landmarks";
    f.score = d.detection_confidence;
    const auto back = [s](double v) { return v / s; };
    const int x0 = static_cast<int>(std::lround(back(static_cast<double>(d.rect.left()))));
    const int y0 = static_cast<int>(std::lround(back(static_cast<double>(d.rect.top()))));
    const int x1 = static_cast<int>(std::lround(back(static_cast<double>(d.rect.right() + 1))));
    const int y1 = static_cast<int>(std::lround(back(static_cast<double>(d.rect.bottom() + 1))));
    f.box = cv::Rect(x0, y0, x1 - x0, y1 - y0) & cv::Rect(0, 0, gray.cols, gray.rows);
    f.landmarks.reserve(shape.num_parts());
    for (unsigned long k = 0; k < shape.num_parts(); ++k) {
      const dlib::point p = shape.part(k);
      f.landmarks.emplace_back(static_cast<float>(back(static_cast<double>(p.x()))),
                               static_cast<float>(back(static_cast<double>(p.y()))));
    }
    if (f.eye_distance_px() < o.min_eye_distance_px * 0.75) continue;  // below what was asked
    out.faces.push_back(std::move(f));
  }
  return out;
}

#else

Result<FaceSearch> find_faces_with_landmarks(const cv::Mat&, const FaceOptions&) {
  return fail(
      "faces: this build has no landmark finder (dlib was not found when it was configured: "
      "install Debian's libdlib-dev and libdlib-data, or use --faces cascades)");
}

#endif

}  // namespace sketchbot::vision
