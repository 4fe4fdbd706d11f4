// A face's features as deliberate lines, from its 68 landmarks (faces.hpp): what a portrait
// artist draws first and keeps the shading off. docs/portraits.md, "Features".
//
// Per face: the eye openings (closed loops through points 36-41, 42-47) and their irises (a
// circle in each opening, when the opening is at least three pens high), the brows, the nose
// bridge and the nostrils' line, the lips' outline and their parting (when the mouth is open by
// more than a pen), and the jaw (on faces turned less than about 20 degrees: further, the
// model's jaw runs across the cheek); glasses where the picture shows them (glasses_lines). Every
// part is a smooth curve through its points (a centripetal Catmull-Rom spline, sampled every half
// pixel of the picture) so that eight points of an eye are not drawn as an octagon. Parts smaller
// than the pen can draw are left out: a face whose eyes are fewer than six pen widths apart keeps
// only its jaw, brows and eye openings.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "sketchbot/kinematics/image_map.hpp"
#include "sketchbot/vision/faces.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

struct FeatureStats {
  int faces = 0;       ///< faces with landmarks drawn
  int glasses = 0;     ///< faces whose glasses were found and drawn (glasses_lines)
  int hair = 0;        ///< faces with a hairline or a head's outline drawn (hair_lines)
  int hair_lines = 0;  ///< of `lines`, the hair's (hairlines and heads' outlines)
  int lines = 0;       ///< feature lines
  double length_px = 0;
};

/// How much of each face is drawn: a time budget too short for every face's features (a large
/// group in the booth's 120 s) takes less of each, with every face kept.
enum class FeatureDetail {
  /// jaw, brows, eye openings and irises, nose, lips and their parting; the glasses, the hairline
  /// and the head's outline traced on the picture (prepare.cpp)
  full,
  reduced,  ///< jaw, brows, eye openings and the lips' parting: six lines a face; the hairline
  least,    ///< jaw, eye openings and the lips' parting: four lines a face
};
const char* to_string(FeatureDetail d);

/// The features of every face with landmarks, in the picture's pixels; `pen_px` is the pen's
/// width there. A face whose eyes are fewer than six pens apart keeps its jaw, brows and eye
/// openings at most.
Polylines feature_lines(const std::vector<Face>& faces, double pen_px,
                        FeatureStats* stats = nullptr, FeatureDetail detail = FeatureDetail::full);

/// A centripetal Catmull-Rom spline through `pts` (a loop when `closed`), sampled about every
/// `step` pixels: smooth, without loops or cusps between its points.
Polyline smooth_curve(const std::vector<cv::Point2d>& pts, bool closed, double step);

/// A face's glasses, from the picture (`gray`, its pixels): each rim a dark ridge that rings its
/// eye, looked for along 36 rays from the eye's centre between 0.25 and 0.68 eye distances, as
/// the darkest point deeper than both sides (1.5 px or 0.06 eye distances off) by 15 % of the
/// face's contrast; a rim where three rays in four find one and neighbouring radii keep within
/// 0.05 eye distances (in the median), smoothed by a median of five. Glasses are both rims, and
/// the bridge between them; a face whose eyes are under 12 px apart, or with one rim, has none.
Polylines glasses_lines(const cv::Mat& gray, const Face& f);

/// A face's hair, from the picture (`gray`, its pixels), along 29 rays from the eyes' middle
/// fanned over the head from temple to temple (every 6 degrees, to 84 degrees either side of
/// the face's up direction), each starting 0.15 eye distances beyond the brows or the temples'
/// landmarks. An edge on a ray is where the smoothed picture's means over 0.08 eye distances on
/// either side differ by a quarter of the face's contrast. The hairline is a ray's first edge
/// within 1.1 eye distances whose inner side is the cheeks' grey (within 3.5 robust
/// deviations); the head's outline is the strongest edge beyond it (or, without a hairline,
/// beyond the brows), within 2.3 eye distances of the search's start. Each is drawn where five
/// rays or more in a row found it without a jump of 0.12 eye distances, the hairline only when
/// half the rays found one. A bald head's outline is found as the hairline at the temples and
/// as the outline over the top. A face whose eyes are under 12 px apart has none.
struct HairLines {
  Polylines hairline;
  Polylines outline;
};
HairLines hair_lines(const cv::Mat& gray, const Face& f);

/// `lines` cut wherever they come within `margin_px` of `keep` (in a picture of `size`);
/// pieces shorter than `min_px` are dropped. What keeps the hatching and the salient lines off
/// the features.
Polylines keep_off(const Polylines& lines, const Polylines& keep, double margin_px, cv::Size size,
                   double min_px);

/// Whether a drawing reads as its faces: the project's own finder run on the drawing as the pen
/// draws it (rendered at 6 px/mm with the pen's width, blurred by 0.5 mm), each face of the
/// picture looked for there.
struct FaceRead {
  cv::Rect box;               ///< the picture's face (its pixels)
  bool read = false;          ///< a face found in the drawing over it (their boxes overlap by half)
  double landmark_error = 0;  ///< when read: the landmarks' mean distance, over the eye distance
};
struct FaceReadCheck {
  std::vector<FaceRead> faces;
  int read = 0;
  double ms = 0;
};

/// The drawing as the check sees it: `strokes` rendered with the pen's width at 6 px/mm over
/// the picture's box (`image` pixels, through `map`), white paper and black ink, blurred by
/// 0.5 mm.
cv::Mat seen_drawing(const Polylines& strokes, const kinematics::ImageToTable& map, cv::Size image,
                     double pen_width_m);

/// A second opinion on whether the drawing reads as the photo's people, from a detector that is
/// not the project's: OpenCV's Haar cascades (frontal face alt2 and profile, both ways), which
/// share neither features nor training with dlib's HOG finder or the LBP fallback. It is run on
/// the photo and on the drawing in one frame (the photo scaled to the drawing's pixels); a face
/// of the photo counts as read where a face is found in the drawing over it (boxes overlapping
/// by half). It also runs where our finder found no face, so that missed faces show.
struct FaceWitness {
  std::string detector;         ///< the cascades' files
  std::vector<cv::Rect> photo;  ///< the faces it finds on the photo (working picture's pixels)
  std::vector<bool> read;       ///< per face of `photo`: found again in the drawing
  int in_drawing = 0;           ///< faces it finds in the drawing
  int read_count() const;
  double ms = 0;
};

/// The Haar cascades' folder: SKETCHBOT_HAAR_CASCADES, else Debian's opencv-data folders;
/// fails with the package's name when they are missing.
Result<std::string> find_haar_cascades();

/// The witness over `drawing` (seen_drawing's picture of the working picture, `picture` pixels)
/// and the photo's `gray` pixels (the source's, or the working picture itself); its boxes are in
/// the working picture's pixels, as the faces' are.
Result<FaceWitness> witness_faces_read(const cv::Mat& drawing, const cv::Mat& gray,
                                       cv::Size picture);

/// The check of a drawing's `strokes` (table metres, through `map`, from a picture of `image`
/// pixels) against the picture's `faces`; fails only when the finder cannot run.
Result<FaceReadCheck> check_faces_read(const Polylines& strokes,
                                       const kinematics::ImageToTable& map, cv::Size image,
                                       const std::vector<Face>& faces, double pen_width_m);

}  // namespace sketchbot::vision
