// Tone by hatching, and the salient lines of a portrait. docs/sketch-plan.md, "Tone and
// portraits".
//
// The pen model: a line of width w drawn at pitch p covers w / p of the paper; hatch layers
// laid over each other cover 1 − ∏(1 − cᵢ). A place under k layers is C_k = 1 − ∏ᵢ≤ₖ(1 − cᵢ)
// dark, and layer k is drawn where the picture's darkness (1 − grey / 255, times the budget's
// scale) is nearer C_k than C_{k−1}: the blurred drawing matches the picture's tone instead of
// over-inking it, and paper lighter than half of C_1 stays white.
//
// The directions follow the picture: the edge tangent flow, here the minor eigenvector of the
// structure tensor smoothed over a few millimetres (the direction along the edges, as Kang, Lee
// and Chui's ETF), with a weak bias to 45° where the picture is flat. Layer k runs at
// kLayerAngles[k] to that flow, so the second layer crosses the first. Each layer is a set of
// evenly spaced streamlines of its field (Jobard and Lefer's seeding: a new line starts one
// pitch beside an accepted one and stops half a pitch from any other), stopping at the edge of
// the layer's region; then the ends of neighbouring lines are linked into zig-zag strokes where
// the link stays inside that region and crosses no other line of the layer.
//
// Everything here works in image pixels; `m_per_px` (the image→table map's scale) turns the
// pen's width and the pitch on the paper into pixels.
#pragma once

#include <opencv2/core.hpp>
#include <vector>

#include "sketchbot/core/result.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

struct ToneOptions {
  double pen_width_m = 0.0005;  ///< the pen's line on the paper
  /// w / p of every layer (a 0.5 mm pen at 1.2 mm pitch). (Sparser first layers, for smaller
  /// steps in the light tones, raised the correlation by 0.01–0.03 and lowered SSIM by
  /// 0.05–0.1: their wider pitch shows through the blur. docs/sketch-plan.md.)
  double layer_cover = 0.5 / 1.2;
  int layers = 6;               ///< at most; the darkest place is 1 − (1 − cover)^layers
  double flow_sigma_m = 0.005;  ///< smoothing of the structure tensor on the paper
  double tone_blur_m = 0.0004;  ///< the picture's tone is read through this Gaussian
  bool link = true;             ///< zig-zag: link neighbouring hatch ends
  /// The budget's knob: the darkness is multiplied by `scale`, faces' as the rest's (darkening
  /// the faces relative to the rest lowered both the whole picture's correlation and the
  /// faces', docs/sketch-plan.md).
  double scale = 1.0;
  /// The share of each face box, its lightest pixels, whose tone is left as paper: a face's
  /// light side unhatched, so that its features' lines read and its shadows carry the form (0:
  /// hatched as the rest). Relative to the face's own tones, so it holds for any skin and light.
  double face_highlights = 0.7;
};

/// Checks the options; returns a one-line reason or "".
Result<> check(const ToneOptions& o);

/// The angle of layer k to the flow, in degrees.
inline constexpr double kLayerAngles[] = {0, 90, 45, 135, 22.5, 112.5};
inline constexpr int kMaxLayers = 6;
/// C_0 = 0 … C_layers: the darkness of a place under k layers, 1 − ∏(1 − cᵢ).
std::vector<double> tone_levels(const ToneOptions& o);

struct ToneStats {
  double pitch_m = 0;              ///< the densest layers' pitch (pen width / layer_cover)
  std::vector<double> pitches_m;   ///< each layer's
  int layers_drawn = 0;            ///< layers with at least one line
  int lines = 0;                   ///< streamlines accepted, every layer
  int links = 0;                   ///< joined into zig-zags
  double length_px = 0;            ///< hatch length, image pixels
  std::vector<double> thresholds;  ///< darkness from which layer k is drawn
};

/// The flow's angle (radians, the direction along the edges) at every pixel: CV_32FC1.
cv::Mat tangent_flow(const cv::Mat& gray, double sigma_px);

/// The target darkness (0 paper, 1 black) the hatching draws: the picture's, blurred, times the
/// scale; inside each of `faces` (with a soft edge) its lightest face_highlights share is paper.
/// CV_32FC1.
cv::Mat target_darkness(const cv::Mat& gray, double m_per_px, const ToneOptions& o,
                        const std::vector<cv::Rect>& faces = {});

/// The hatching of an 8-bit grey picture, in image pixels. `flow` from tangent_flow (empty:
/// computed here).
Polylines hatch_tone(const cv::Mat& gray, double m_per_px, const ToneOptions& o,
                     ToneStats* stats = nullptr, const cv::Mat& flow = {},
                     const std::vector<cv::Rect>& faces = {});

/// A solid fill of `mask` (image pixels): evenly spaced streamlines of `flow` (the direction
/// along the picture's edges) `sep_px` apart, ends linked into zig-zags inside the mask.
Polylines fill_area(const cv::Mat& mask, double sep_px, const cv::Mat& flow);

/// The reference the targets are measured against: the simple hatching a newcomer writes, a
/// fixed grid of `levels` layers at 0°, 90°, 45°, 135°, all at one pitch, layer k where the
/// darkness exceeds k / (levels + 1); straight lines, each run one stroke.
Polylines grid_hatching(const cv::Mat& gray, double m_per_px, double pitch_m, int levels = 4);

// ---- Salient lines (portrait mode) ------------------------------------------------------------

struct LineOptions {
  double sigma_m = 0.0006;        ///< the DoG's inner Gaussian on the paper
  double k = 1.6;                 ///< outer / inner
  double threshold = 0.035;       ///< darker than the surround by this (0..1) is a line
  double face_threshold = 0.022;  ///< the same inside face boxes: more of a face's lines
  double flow_length_m = 0.0012;  ///< the response is smoothed along the flow over ± this
  double min_length_m = 0.003;    ///< shorter lines are dropped (inside faces half, outside twice)
  double max_darkness = 0.5;      ///< outside faces: lines on darker surroundings are dropped
};

Result<> check(const LineOptions& o);

/// Dark lines: a flow-based difference of Gaussians (Winnemöller's XDoG thresholded hard, its
/// response smoothed along the tangent flow first, as FDoG), thinned and traced to centrelines,
/// smoothed; short ones dropped. Image pixels.
Polylines salient_lines(const cv::Mat& gray, double m_per_px, const LineOptions& o,
                        const std::vector<cv::Rect>& faces, const cv::Mat& flow,
                        cv::Mat* mask_out = nullptr);

}  // namespace sketchbot::vision
