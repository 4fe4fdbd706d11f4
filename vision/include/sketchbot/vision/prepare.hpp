// Offline stroke preparation, the whole pipeline for a picture: lines (the ink's centrelines,
// or the Canny edges, chosen by TraceMode) → polylines → image→table map → clean-up and
// postman routing → order. SVG line art joins it at the map (svg_input.hpp). Host only;
// allocates freely.
//
// The map is the paper's eq. 7–8 (kinematics::ImageToTable) of the image box [0, w] × [0, h]
// onto the region; everything after it works in table metres, so tolerances are lengths on
// the paper.
#pragma once

#include <chrono>
#include <optional>
#include <span>
#include <string>
#include <string_view>

#include "sketchbot/kinematics/image_map.hpp"
#include "sketchbot/vision/edges.hpp"
#include "sketchbot/vision/faces.hpp"
#include "sketchbot/vision/features.hpp"
#include "sketchbot/vision/ink.hpp"
#include "sketchbot/vision/order.hpp"
#include "sketchbot/vision/svg_input.hpp"
#include "sketchbot/vision/tone.hpp"
#include "sketchbot/vision/trace.hpp"

namespace sketchbot::vision {

/// What is traced. Each mode is a row of the table below (modes()), which also feeds
/// sketch-plan's --mode, its --help and docs/sketch-plan.md.
enum class TraceMode { automatic, ink, centerline, border, svg, tone, portrait };
const char* to_string(TraceMode m);

struct PrepareOptions {
  EdgeOptions edges;
  TraceMode mode = TraceMode::automatic;
  InkOptions ink;
  ToneOptions tone;
  LineOptions lines;
  FaceOptions faces;
  bool salient = true;  ///< portrait: draw the salient lines (else only the tone)
  /// Portrait: draw the faces' features from their landmarks first, and keep the salient lines
  /// and the hatching two pen widths off them (features.hpp).
  bool features = true;
  /// Portrait features: trace each face's hairline and head outline (hair_lines) too.
  bool hair = true;
  /// How much of each face the features draw (a budget's last resort: FeatureDetail).
  FeatureDetail feature_detail = FeatureDetail::full;
  /// Ink mode: fill the ink wider than two pens (tone.pen_width_m) with lines a pen apart, and
  /// outline it. -1: for bold line art only (looks_like_bold_line_art), 0 never, 1 always.
  int fill_ink = -1;
  /// Faces already found (a budget's second try): used instead of searching again.
  std::optional<std::vector<Face>> faces_given;
  /// The picture faces are searched in: the source at its own resolution (small faces and
  /// groups stay findable), of which the prepared picture is a scaled copy; empty: the
  /// prepared picture itself.
  cv::Mat face_source;
  int smooth_passes = 2;  ///< centerline only: (1, 2, 1) passes over the pixel chains
  kinematics::TableRegion region{0.0, 0.15, 0.0, 0.10};  ///< the paper's 15 × 10 cm
  kinematics::FitMode fit = kinematics::FitMode::fit;
  kinematics::VToTableY v_to_y = kinematics::VToTableY::decreasing;
  double simplify_m = 0.00025;    ///< Douglas–Peucker tolerance; 0 = keep every point
  double min_length_m = 0.0005;   ///< strokes shorter than this are dropped
  double join_radius_m = 0.0005;  ///< the pen's line width: ends and gaps this close are joined
  /// Postman routing: odd junctions are paired by paths up to this long, drawn twice instead
  /// of lifting. The default is what a lift costs under the default motion limits and a 10 mm
  /// lift (vision::retrace_break_even_m, 14 mm with the blended hops of the timed path; it was
  /// 12.97 mm with rest-to-rest lifts); sketch-plan computes it for its limits.
  double retrace_m = 0.014;
  OrderMethod order = OrderMethod::two_opt;
  bool seams = true;
  long long two_opt_budget = 4'000'000;
  std::optional<cv::Point2d> home_m;  ///< where the pen starts; default (x_min, y_min)
};

/// Checks the options; returns a one-line reason or "".
Result<> check(const PrepareOptions& o);

struct StageTimes {
  double edges_ms = 0, trace_ms = 0, map_ms = 0, cleanup_ms = 0, order_ms = 0;
  double faces_ms = 0;  ///< face detection (automatic on photos, portrait)
  [[nodiscard]] double total_ms() const {
    return edges_ms + trace_ms + map_ms + cleanup_ms + order_ms + faces_ms;
  }
};

struct Prepared {
  Polylines strokes;  ///< table frame, metres, in drawing order
  /// The pens (SVG layers or colours: prepare_pen_lines), and each stroke's; both empty for
  /// one pen.
  std::vector<SvgPen> pens;
  std::vector<int> stroke_pen;
  TraceMode mode = TraceMode::centerline;  ///< the mode used (never automatic)
  std::string mode_reason;                 ///< why automatic chose it (with the figures)
  std::optional<Ink> ink;                  ///< found by automatic and ink modes
  double ink_width_px = 0;                 ///< ink mode: the lines' median width (ink_width_px)
  /// The lines the strokes should cover: the Canny edges, or in ink mode the ink's skeleton.
  Edges edges;
  kinematics::ImageToTable map;
  cv::Point2d home_m;
  TraceCounts trace;  ///< centerline mode
  int traced = 0;     ///< polylines out of the tracer
  /// Length of the lines on the table: the skeleton's pixel chains (each edge or ink line once,
  /// unsmoothed), mapped. The reference for pen-down length in every mode.
  double edge_length_m = 0;
  int bridged = 0;  ///< ends extended onto another line across a gap under the join radius
  int merged = 0;   ///< joins of near ends before ordering
  int dropped = 0;  ///< too short
  OrderStats order;
  StageTimes ms;
  /// Tone and portrait modes.
  std::vector<Face> faces;  ///< found (automatic on photos, portrait)
  bool faces_searched = false;
  std::string faces_note;  ///< where the cascades came from, or why none were searched
  ToneStats tone;
  FeatureStats features;     ///< portrait: the faces' features, from their landmarks
  int first_strokes = 0;     ///< traced lines routed and ordered first (the features)
  int salient_lines = 0;     ///< portrait: salient lines traced
  bool filled = false;       ///< ink mode: wide ink filled
  double fill_length_m = 0;  ///< the fill and its outline
  double salient_length_m = 0;
  double hatch_length_m = 0;
  [[nodiscard]] std::vector<cv::Rect> face_boxes() const {
    std::vector<cv::Rect> b;
    for (const Face& f : faces) b.push_back(f.box);
    return b;
  }
};

/// The whole pipeline on an 8-bit grayscale image. Fails with a one-line reason for an empty
/// image, bad options, a region the map refuses, or no edges (or nothing left to draw).
Result<Prepared> prepare(const cv::Mat& gray, const PrepareOptions& o);

/// The same from given lines (SVG input): `lines` in the units `map` maps (an SVG's root user
/// units), then map, simplify, bridge, merge and route, drop, order. No edges, no coverage.
Result<Prepared> prepare_lines(Polylines lines, const kinematics::ImageToTable& map,
                               const PrepareOptions& o);

/// The same, pen by pen (an SVG's layers or colours: SvgDrawing::pens): each pen's lines
/// are routed and ordered on their own, the first from the home, each next one from where the
/// pen before it ended; the strokes come in pen order, one pen change between pens. A pen
/// whose lines are all too short is left out. With one pen, prepare_lines.
Result<Prepared> prepare_pen_lines(const Polylines& lines, const std::vector<SvgPen>& pens,
                                   const std::vector<int>& line_pen,
                                   const kinematics::ImageToTable& map, const PrepareOptions& o);

/// One drawing mode: its word, what it draws (for --help and the docs), and how it makes its
/// lines. `lines` gets the picture, the options and the preparation so far (the map, the ink
/// and the faces found); it sets what it measured (edges, trace counts, the reference length,
/// the stage times from `t0`) and returns the lines, in image pixels, to map and route. Modes a
/// user cannot ask for by word (svg: given lines) have `chosen_by_word` false; automatic has no
/// `lines` of its own (it picks another row).
struct ModeRow {
  TraceMode mode;
  const char* word;
  const char* draws;
  bool chosen_by_word;
  Result<Polylines> (*lines)(const cv::Mat& gray, const PrepareOptions& o, Prepared& out,
                             std::chrono::steady_clock::time_point t0);
};

/// Every mode, automatic first.
std::span<const ModeRow> modes();
/// The row of a mode.
const ModeRow& mode_row(TraceMode m);
/// The mode a user named, if any mode a user can name has that word.
std::optional<TraceMode> mode_from_word(std::string_view word);
/// The words a user can give, joined: "auto, ink, ..., tone or portrait" (sep ", ", last " or ").
std::string mode_words(std::string_view sep, std::string_view last);

/// Fraction of the Canny edge pixels within `radius_px` (chessboard distance, on the pixel
/// lattice) of a pixel some stroke passes through, the strokes mapped back into the image.
double edge_coverage(const Prepared& p, int radius_px = 1);

/// Pen-down length (table units) that runs beside another pass: the strokes, mapped back into
/// the image and sampled every ½ px, where another pass runs parallel (directions within 25°)
/// more than ¾ px and at most `within_px` away across the line (and at most within_px along
/// it). "Another pass" is another stroke, or the same
/// stroke more than 3 × within_px further along it. Only runs of such samples at least
/// 3 × within_px long count (lines that merely pass close are the picture). Border following around
/// an ink line draws its two sides this way; an ink line drawn once along its middle does not, and
/// a retraced piece lies on top of its first pass (not beside it).
double side_by_side_length(const Prepared& p, double within_px);

/// Total length of the polylines.
double total_length(const Polylines& lines);

}  // namespace sketchbot::vision
