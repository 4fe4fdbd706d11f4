// Ink: the dark strokes of line art and text, found by thresholding rather than by their edges,
// and the rule that decides whether a picture is line art (draw the ink's centreline) or
// something else (draw its edges). docs/sketch-plan.md, "Modes".
//
// The paper is first flattened: a grey closing (dilation then erosion of the brightness) with a
// disc larger than any ink line removes the lines and leaves the paper's own shading, and each
// pixel is divided by it, so a page photographed under uneven light becomes white paper with
// dark lines. Otsu's threshold on the flattened histogram then separates ink from paper.
#pragma once

#include <opencv2/core.hpp>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::vision {

struct InkOptions {
  int background_px = -1;  ///< closing disc diameter; -1 = automatic, 0 = no flattening
  int threshold = -1;      ///< on the flattened image, 0..255; -1 = Otsu
};

/// Checks the options; returns a one-line reason or "".
Result<> check(const InkOptions& o);

struct Ink {
  cv::Mat mask;             ///< CV_8UC1, 255 on ink
  int background_px = 0;    ///< the closing disc used (0 = none)
  int threshold = 0;        ///< the threshold used, on the flattened image
  int strong = 0;           ///< a piece of ink is kept only if some pixel is this dark
  double ink_fraction = 0;  ///< ink pixels / all pixels
  double contrast = 0;      ///< mean paper − mean ink, flattened, 0..255
  int wide_px = 0;  ///< the opening disc that tells lines from areas (longer side / 60, ≥ 5)
  double wide_share = 0;  ///< share of the ink that survives an opening with that disc
  double width_px = 0;  ///< median line width: 2 × (distance to the paper) − ½ on the centreline
  double two_tone_share = 0;  ///< pixels in the darkest or lightest quarter of the grey range
};

/// Finds the ink of an 8-bit grayscale image.
Ink find_ink(const cv::Mat& gray, const InkOptions& o);

/// The median width of the ink's lines, in pixels, from its skeleton (its thinned mask): twice
/// the distance to the paper on the skeleton, less half a pixel.
double ink_width_px(const cv::Mat& ink, const cv::Mat& skeleton);

/// The automatic mode's rule: line art, to be drawn along the ink's centreline, when
///   - the ink covers kMinInk..kMaxInk of the picture (a minority, but there is some),
///   - it is dark against the paper: contrast ≥ kMinContrast, and
///   - it is lines, not areas: at most kMaxWideShare of it survives an opening with a disc of
///     wide_px, 1/60 of the longer side (5 px at 300 px). Lines up to about 4 px wide at 300 px
///     (1.3 % of the picture) vanish; the dark areas of photos and silhouettes stay, and so do
///     lines so wide that their outline is the better drawing.
/// Anything else is drawn by its edges. `why` says which test decided, with the figures.
struct ModeRule {
  static constexpr double kMinInk = 0.002, kMaxInk = 0.25;
  static constexpr double kMinContrast = 60;
  static constexpr double kMaxWideShare = 0.30;
};
bool looks_like_line_art(const Ink& ink, std::string* why);

/// Bold line art (icons, logos, lettering in wide strokes): not line art only because its
/// strokes are wide, on a picture of two tones. Its ink covers kMinInk..kMaxInk, its contrast
/// is at least kMinBoldContrast, and at least kMinTwoToneShare of its pixels are in the darkest
/// or lightest quarter of the grey range (drawn icons: 0.99; the bundled photos: 0.2–0.6, the
/// astronaut's contrast is 186). Drawn in ink mode with its wide ink filled (fill_area), as a
/// plotter draws a solid shape, instead of by the outlines of its edges.
inline constexpr double kMinBoldContrast = 180;
inline constexpr double kMinTwoToneShare = 0.9;
bool looks_like_bold_line_art(const Ink& ink, std::string* why);

}  // namespace sketchbot::vision
