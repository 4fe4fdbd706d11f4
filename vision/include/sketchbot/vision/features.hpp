// A face's features as deliberate lines, from its 68 landmarks (faces.hpp): what a portrait
// artist draws first and keeps the shading off. docs/drawing-modes.md, "Features".
//
// Per face: the eye openings (closed loops through points 36-41, 42-47) and their irises (a
// circle in each opening, when the opening is at least three pens high), the brows, the nose
// bridge and the nostrils' line, the lips' outline and their parting (when the mouth is open by
// more than a pen), and the jaw (on faces turned less than about 20 degrees: further, the
// model's jaw runs across the cheek). Every part is a smooth curve through its points (a
// centripetal Catmull-Rom spline, sampled every half pixel of the picture) so that eight points of
// an eye are not drawn as an octagon. Parts smaller than the pen can draw are left out: a face
// whose eyes are fewer than six pen widths apart keeps only its jaw, brows and eye openings.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "sketchbot/vision/faces.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

struct FeatureStats {
  int faces = 0;  ///< faces with landmarks drawn
  int lines = 0;  ///< feature lines
  double length_px = 0;
};

/// The features of every face with landmarks, in the picture's pixels; `pen_px` is the pen's
/// width there.
Polylines feature_lines(const std::vector<Face>& faces, double pen_px,
                        FeatureStats* stats = nullptr);

/// `lines` cut wherever they come within `margin_px` of `keep` (in a picture of `size`);
/// pieces shorter than `min_px` are dropped. What keeps the hatching and the salient lines off
/// the features.
Polylines keep_off(const Polylines& lines, const Polylines& keep, double margin_px, cv::Size size,
                   double min_px);

}  // namespace sketchbot::vision
