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

namespace sketchbot::motion {

inline constexpr int kPlanVersion = 1;

struct Stroke {
  std::vector<std::array<double, 2>> points_m;  ///< table frame x, y
  bool closed = false;  ///< the last point returns to the first (drawn as given; informative)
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

struct Plan {
  std::string source_file;
  PlanSource source;
  std::optional<std::array<double, 4>> region_m;  ///< x_min, x_max, y_min, y_max, if given
  std::vector<Stroke> strokes;
  [[nodiscard]] std::size_t point_count() const;
};

/// Reads a plan; every error names file:line:column. Nothing is returned on any error.
std::optional<Plan> load_plan(const std::string& path, config::Diagnostics& diag);
std::optional<Plan> parse_plan(std::string_view yaml_text, config::Diagnostics& diag);

/// The plan as YAML text in the format load_plan reads (round trip exact to 1e-9 m).
std::string plan_to_yaml(const Plan& plan);

}  // namespace sketchbot::motion
