// Image → table map (paper eq. 7–8): a linear map of an image-space box onto the drawing region.
//
// Image coordinates: u to the right, v downwards (pixels, as images are stored). Table
// coordinates: metres in the table frame. By default the image's top edge goes to the region's
// far edge (y_max), so a picture reads upright from where the robot sits; `v_to_table_y` can
// flip that. `fit` (default) keeps the aspect ratio and centres the picture; `stretch` fills the
// region as the paper's printed map does. Real-time safe to apply; make() is start-up code.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "sketchbot/core/result.hpp"

namespace sketchbot::kinematics {

enum class FitMode { fit, stretch };
/// Which way table y runs as image v grows (down the picture).
enum class VToTableY { decreasing, increasing };

struct ImageBox {
  double u_min = 0, u_max = 0, v_min = 0, v_max = 0;
};
struct TableRegion {
  double x_min_m = 0, x_max_m = 0, y_min_m = 0, y_max_m = 0;
};

struct ImageToTable {
  // table x = x0 + sx·u ;  table y = y0 + sy·v
  double sx = 0, sy = 0, x0 = 0, y0 = 0;

  [[nodiscard]] Eigen::Vector2d apply(double u, double v) const noexcept {
    return {x0 + sx * u, y0 + sy * v};
  }
  /// Metres per pixel (the same on both axes in fit mode).
  [[nodiscard]] double scale_x() const noexcept { return sx < 0 ? -sx : sx; }
  [[nodiscard]] double scale_y() const noexcept { return sy < 0 ? -sy : sy; }

  /// Builds the map of `box` onto `region`. Errors: an empty region, a box with no extent (in
  /// stretch mode: in either direction), non-finite numbers.
  static Result<ImageToTable> make(const ImageBox& box, const TableRegion& region, FitMode mode,
                                   VToTableY dir);
};

}  // namespace sketchbot::kinematics
