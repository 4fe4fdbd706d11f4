// Stroke plans: what sketch-plan writes and sketchd draws (docs/plan-format.md).
//
// Strokes are polylines of table-frame points in metres; the pen is down along each stroke
// and up between strokes. Start-up code only (allocates, reports errors with file:line:col).
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "sketchbot/config/diagnostics.hpp"
#include "sketchbot/core/colour.hpp"

namespace sketchbot::motion {

inline constexpr int kPlanVersion = 1;

struct Stroke {
  std::vector<std::array<double, 2>> points_m;  ///< table frame x, y
  bool closed = false;  ///< the last point returns to the first (drawn as given; informative)
  int pen = 0;          ///< index into Plan::pens (0 when the plan lists none)
  config::Mark mark;    ///< where the stroke starts in the file
};

struct PlanSource {
  std::string image;  ///< the image it was prepared from ("" if none)
  int width_px = 0;
  int height_px = 0;
  /// The part of the image that was drawn ([x, y, width, height] in its pixels), when it was
  /// framed (a portrait's head and shoulders); absent: all of it.
  std::optional<std::array<int, 4>> crop_px;
};

/// A pen the plan is drawn with: what the operator is asked to put in at a pen change.
struct Pen {
  std::string name;    ///< e.g. the SVG layer's label ("1 outline") or its colour
  std::string colour;  ///< a CSS colour (#rrggbb, #rgb, rgb(r, g, b) or a basic name)
};

/// A colour as 8-bit RGB: #rrggbb, #rgb, rgb(r, g, b) and CSS's basic names (black, white,
/// red, green, blue, ... grey/gray, orange, brown, pink, purple); nullopt for anything else.
/// colour_hex writes #rrggbb.
using core::colour_hex;
using core::parse_colour;

struct Plan {
  std::string source_file;
  PlanSource source;
  /// The pens, in the order they are first wanted (empty: one pen, unnamed). A stroke's
  /// `pen` indexes it; sketchd waits for the operator wherever the pen changes.
  std::vector<Pen> pens;
  std::optional<std::array<double, 4>> region_m;  ///< x_min, x_max, y_min, y_max, if given
  std::vector<Stroke> strokes;
  [[nodiscard]] std::size_t point_count() const;
  /// How many times the pen changes from one stroke to the next.
  [[nodiscard]] int pen_changes() const;
  /// The pen's name for people: "pen 2 (red, #ff0000)"; "the pen" for a plan without pens.
  [[nodiscard]] std::string pen_label(int pen) const;
};

/// Reads a plan; every error names file:line:column. Nothing is returned on any error.
std::optional<Plan> load_plan(const std::string& path, config::Diagnostics& diag);
std::optional<Plan> parse_plan(std::string_view yaml_text, config::Diagnostics& diag);

/// The plan as YAML text in the format load_plan reads (round trip exact to 1e-9 m).
std::string plan_to_yaml(const Plan& plan);

}  // namespace sketchbot::motion
