// Faces in a picture, for portrait mode: OpenCV's objdetect cascades from Debian's opencv-data.
// docs/sketch-plan.md, "Portraits".
//
// Two cascades, both trained and shipped by OpenCV: lbpcascade_frontalface_improved.xml for
// faces seen from the front, and lbpcascade_profileface.xml for a face turned to the side (it
// finds faces looking one way; the mirrored picture gives the other). They are looked for in
// $SKETCHBOT_CASCADES, then /usr/share/opencv4/lbpcascades (Debian 12's opencv-data), then
// /usr/share/opencv/lbpcascades. Overlapping finds are merged. The LBP cascades, not the Haar
// ones beside them: on the bundled photos the frontal LBP cascade loads in 1 ms instead of 9 ms
// and searches a picture and its mirror image in 12–22 ms instead of 47–70 ms (Haar alt2), and
// both find the same faces (docs/sketch-plan.md).
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

struct FaceOptions {
  double min_size = 0.08;  ///< smallest face side, as a fraction of the picture's shorter side
  /// Also the profile cascade (both ways). Off by default: it found no face on the bundled
  /// photos (not even the camera man's profile) and triples the search time.
  bool profile = false;
};

struct Face {
  cv::Rect box;      ///< image pixels
  std::string kind;  ///< "frontal", "profile"
};

struct FaceSearch {
  std::vector<Face> faces;
  std::string cascades;  ///< the folder the cascades came from
};

/// The folder with the cascades, or an error saying where it looked and which package has them.
Result<std::string> find_cascades();

/// Faces in an 8-bit grey picture; fails when the cascades are missing or unreadable.
Result<FaceSearch> detect_faces(const cv::Mat& gray, const FaceOptions& o = {});

}  // namespace sketchbot::vision
