// Faces in a picture, for portrait mode and for framing. docs/sketch-plan.md, "Portraits".
//
// Two finders:
// - landmarks (the default): dlib's HOG face detector (built into dlib; its five windows find
//   faces from the front and turned up to about 30 degrees) and its 68-point shape predictor
//   (shape_predictor_68_face_landmarks.dat from Debian's libdlib-data, looked for in
//   $SKETCHBOT_DLIB_MODELS, then /usr/share/dlib): each face's box and its eyes, brows, nose,
//   mouth and jaw. The picture is enlarged for the search until a face whose eyes are
//   min_eye_distance_px apart fills the detector's 80-pixel window, so small faces and faces in
//   groups are found. The model is loaded once per process (about 1 s).
// - cascades: OpenCV's LBP cascades from Debian's opencv-data, boxes only:
//   lbpcascade_frontalface_improved.xml (and lbpcascade_profileface.xml, both ways, with
//   `profile`), looked for in $SKETCHBOT_CASCADES, then /usr/share/opencv4/lbpcascades, then
//   /usr/share/opencv/lbpcascades. Overlapping finds are merged.
// A missing model or cascade is an error that names the package that has it.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/objdetect.hpp>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

enum class FaceFinder { landmarks, cascades };

struct FaceOptions {
  FaceFinder finder = FaceFinder::landmarks;
  /// landmarks: the smallest face looked for, by the distance between its eyes' centres in the
  /// picture's pixels.
  double min_eye_distance_px = 15;
  /// landmarks: the detector's score a face needs (0: dlib's own threshold).
  double min_score = 0;
  /// landmarks: the model file; "" looks for it (find_landmark_model).
  std::string landmark_model;
  /// cascades: the smallest face side, as a fraction of the picture's shorter side.
  double min_size = 0.08;
  /// cascades: also the profile cascade (both ways). Off by default: it found no face on the
  /// bundled photos (not even the camera man's profile) and triples the search time.
  bool profile = false;
};

/// The 68 landmarks' parts (iBUG 300-W numbering), as [first, last] indices.
struct LandmarkPart {
  const char* name;
  int first, last;
  bool closed;  ///< a loop (the eyes, the lips)
};
inline constexpr LandmarkPart kLandmarkParts[] = {
    {"jaw", 0, 16, false},          {"right brow", 17, 21, false}, {"left brow", 22, 26, false},
    {"nose bridge", 27, 30, false}, {"nostrils", 31, 35, false},   {"right eye", 36, 41, true},
    {"left eye", 42, 47, true},     {"outer lips", 48, 59, true},  {"inner lips", 60, 67, true},
};

struct Face {
  cv::Rect box;                        ///< image pixels
  std::string kind;                    ///< "landmarks", "frontal", "profile"
  double score = 0;                    ///< landmarks: the detector's score
  std::vector<cv::Point2f> landmarks;  ///< 68 points (kLandmarkParts), or none (cascades)
  /// The distance between the eyes' centres (landmarks), else 0.
  [[nodiscard]] double eye_distance_px() const;
  /// The face in a picture scaled by s and then shifted by -offset (a crop of a scaled copy).
  [[nodiscard]] Face mapped(double s, cv::Point2d offset = {}) const;
};

struct FaceSearch {
  std::vector<Face> faces;
  std::string source;  ///< the finder and the file it read (model or cascade folder)
};

/// The landmark model's path, or an error saying where it looked and which package has it.
Result<std::string> find_landmark_model();

/// The folder with the cascades, or an error saying where it looked and which package has them.
Result<std::string> find_cascades();

/// The first folder holding `file`: $`env` if it is set, then `dirs`; else an error naming
/// `what`, where it looked and the package to install (opencv-data). Both cascade finders'.
Result<std::string> find_cascade_folder(const char* env, const std::vector<std::string>& dirs,
                                        const char* file, const std::string& what);

/// The cascade `name` in `dir`, loaded; an error names the file.
Result<cv::CascadeClassifier> load_cascade(const std::string& dir, const char* name);

/// Faces in an 8-bit grey picture with the finder `o` names; fails when its model or cascades
/// are missing or unreadable.
Result<FaceSearch> detect_faces(const cv::Mat& gray, const FaceOptions& o = {});
/// The landmark finder alone (detect_faces with FaceFinder::landmarks).
Result<FaceSearch> find_faces_with_landmarks(const cv::Mat& gray, const FaceOptions& o);

}  // namespace sketchbot::vision
