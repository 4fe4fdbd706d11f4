// The faces-read check's second opinion (features.hpp, FaceWitness): OpenCV's Haar cascades on
// the photo and on the drawing in one frame.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>
#include <opencv2/objdetect.hpp>

#include "sketchbot/vision/features.hpp"

namespace sketchbot::vision {

namespace {

constexpr const char* kFrontal = "haarcascade_frontalface_alt2.xml";
constexpr const char* kProfile = "haarcascade_profileface.xml";

// Two boxes of one face: they overlap by half of the smaller, and neither is over 2.5 times as
// wide as the other (a box round the whole head and shoulders is not the face inside it).
bool same_face(const cv::Rect& a, const cv::Rect& b) {
  const double lo = std::max(1, std::min(a.area(), b.area()));
  const int narrow = std::max(1, std::min(a.width, b.width)), wide = std::max(a.width, b.width);
  return (a & b).area() >= 0.5 * lo && wide <= 2.5 * narrow;
}

// Faces on an 8-bit picture: the frontal cascade, and the profile cascade on the picture and its
// mirror (it knows faces turned one way only); the boxes of one face count once.
std::vector<cv::Rect> find(cv::CascadeClassifier& frontal, cv::CascadeClassifier& profile,
                           const cv::Mat& gray, int min_side) {
  cv::Mat eq;
  cv::equalizeHist(gray, eq);
  const cv::Size min_size(min_side, min_side);
  std::vector<cv::Rect> all, found;
  frontal.detectMultiScale(eq, all, 1.1, 4, 0, min_size);
  profile.detectMultiScale(eq, found, 1.1, 4, 0, min_size);
  all.insert(all.end(), found.begin(), found.end());
  cv::Mat mirrored;
  cv::flip(eq, mirrored, 1);
  profile.detectMultiScale(mirrored, found, 1.1, 4, 0, min_size);
  for (const cv::Rect& r : found) all.emplace_back(eq.cols - r.x - r.width, r.y, r.width, r.height);
  std::vector<cv::Rect> out;
  for (const cv::Rect& r : all) {
    bool seen = false;
    for (const cv::Rect& o : out) seen = seen || same_face(r, o);
    if (!seen) out.push_back(r);
  }
  return out;
}

}  // namespace

int FaceWitness::read_count() const {
  int n = 0;
  for (bool r : read) n += r ? 1 : 0;
  return n;
}

Result<std::string> find_haar_cascades() {
  return find_cascade_folder("SKETCHBOT_HAAR_CASCADES",
                             {"/usr/share/opencv4/haarcascades", "/usr/share/opencv/haarcascades"},
                             kFrontal, "the Haar face cascades");
}

Result<FaceWitness> witness_faces_read(const cv::Mat& drawing, const cv::Mat& gray,
                                       cv::Size picture) {
  const auto t0 = std::chrono::steady_clock::now();
  auto dir = find_haar_cascades();
  if (!dir) return Error{dir.error()};
  auto frontal = load_cascade(*dir, kFrontal);
  if (!frontal) return Error{frontal.error()};
  auto profile = load_cascade(*dir, kProfile);
  if (!profile) return Error{profile.error()};
  FaceWitness w;
  w.detector = *dir + "/{" + kFrontal + ", " + kProfile + "}";
  if (drawing.empty() || gray.empty()) return w;
  // One frame: the drawing (6 px/mm, seen_drawing) at half its pixels, 3 px/mm, which still
  // shows a 5 mm face 15 px tall; the photo at the same pixels.
  cv::Mat seen, photo;
  cv::resize(drawing, seen, cv::Size((drawing.cols + 1) / 2, (drawing.rows + 1) / 2), 0, 0,
             cv::INTER_AREA);
  cv::resize(gray, photo, seen.size(), 0, 0,
             seen.cols < gray.cols ? cv::INTER_AREA : cv::INTER_LINEAR);
  // A face some 5 mm tall on the paper or larger.
  constexpr int kMinSide = 15;
  const std::vector<cv::Rect> in_photo = find(*frontal, *profile, photo, kMinSide);
  const std::vector<cv::Rect> in_drawing = find(*frontal, *profile, seen, kMinSide);
  w.in_drawing = static_cast<int>(in_drawing.size());
  const double sx = static_cast<double>(picture.width) / seen.cols;
  const double sy = static_cast<double>(picture.height) / seen.rows;
  for (const cv::Rect& p : in_photo) {
    bool read = false;
    for (const cv::Rect& d : in_drawing) read = read || same_face(p, d);
    w.read.push_back(read);
    w.photo.emplace_back(
        static_cast<int>(std::lround(p.x * sx)), static_cast<int>(std::lround(p.y * sy)),
        static_cast<int>(std::lround(p.width * sx)), static_cast<int>(std::lround(p.height * sy)));
  }
  w.ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return w;
}

}  // namespace sketchbot::vision
