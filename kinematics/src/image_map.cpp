#include "sketchbot/kinematics/image_map.hpp"

#include <algorithm>
#include <cmath>

namespace sketchbot::kinematics {

Result<ImageToTable> ImageToTable::make(const ImageBox& b, const TableRegion& r, FitMode mode,
                                        VToTableY dir) {
  const double vals[] = {b.u_min,   b.u_max,   b.v_min,   b.v_max,
                         r.x_min_m, r.x_max_m, r.y_min_m, r.y_max_m};
  for (double v : vals) {
    if (!std::isfinite(v)) {
      return fail("non-finite image box or region");
    }
  }
  const double w = b.u_max - b.u_min, h = b.v_max - b.v_min;
  const double rw = r.x_max_m - r.x_min_m, rh = r.y_max_m - r.y_min_m;
  if (!(rw > 0) || !(rh > 0)) {
    return fail("the table region has zero size");
  }
  if (w < 0 || h < 0 || (w == 0 && h == 0) || (mode == FitMode::stretch && (w == 0 || h == 0))) {
    return fail("the image box has no extent to map");
  }
  double kx = 0, ky = 0;  // metres per pixel along u and v
  if (mode == FitMode::stretch) {
    kx = rw / w;
    ky = rh / h;
  } else {
    const double s = std::min(w > 0 ? rw / w : INFINITY, h > 0 ? rh / h : INFINITY);
    kx = ky = s;
  }
  // Centre the picture in the region (a no-op for stretch).
  const double used_w = kx * w, used_h = ky * h;
  const double left = r.x_min_m + (rw - used_w) / 2;
  const double near = r.y_min_m + (rh - used_h) / 2;
  ImageToTable m;
  m.sx = kx;
  m.x0 = left - kx * b.u_min;
  if (dir == VToTableY::decreasing) {
    // v_min (the top of the picture) goes to the far edge.
    m.sy = -ky;
    m.y0 = near + used_h + ky * b.v_min;
  } else {
    m.sy = ky;
    m.y0 = near - ky * b.v_min;
  }
  return m;
}

}  // namespace sketchbot::kinematics
