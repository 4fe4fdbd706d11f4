#include "sketchbot/vision/framing.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace sketchbot::vision {

namespace {

// Around the faces' boxes (brows to chin), as shares of the tallest box: the hair above, the
// neck and shoulders below, the ears and a margin to each side.
constexpr double kAbove = 0.75, kBelow = 1.1, kSide = 0.7;
// A crop keeping this much of the picture's area is not worth making (auto); faces crops
// whenever the crop is smaller than the picture.
constexpr double kMaxKeptArea = 0.9;

}  // namespace

const char* to_string(Framing f) {
  switch (f) {
    case Framing::automatic:
      return "auto";
    case Framing::faces:
      return "faces";
    case Framing::whole:
      return "whole";
  }
  return "?";
}

Frame frame_faces(cv::Size size, const std::vector<Face>& faces, double aspect,
                  const FrameOptions& o) {
  Frame f;
  f.mode = o.mode;
  f.crop = cv::Rect(0, 0, size.width, size.height);
  if (o.mode == Framing::whole) {
    f.reason = "the whole picture (--frame whole)";
    for (const Face& face : faces)
      f.face_share = std::max(f.face_share, static_cast<double>(face.box.height) / size.height);
    return f;
  }
  if (faces.empty()) {
    f.reason = "the whole picture: no face to frame";
    return f;
  }
  cv::Rect u = faces.front().box;
  double h = 0;
  for (const Face& face : faces) {
    u |= face.box;
    h = std::max(h, static_cast<double>(face.box.height));
  }
  const double top = u.y - kAbove * h, bottom = u.y + u.height + kBelow * h;
  double height = std::max(bottom - top, h / o.face_share);
  if (height < o.min_height_px) {
    // A small face: more of the picture around it rather than a magnified blur, centred on
    // the faces so the crop does not only grow downwards.
    f.held_at_floor = true;
    height = o.min_height_px;
  }
  double width = std::max(height * aspect, u.width + 2 * kSide * h);
  // Within the picture. A picture narrower than the drawing's shape keeps its width and the
  // height asked for (the drawing is then narrower than the region), so the shoulders stay.
  width = std::min(width, static_cast<double>(size.width));
  height = std::min(height, static_cast<double>(size.height));
  double x0 = u.x + 0.5 * u.width - 0.5 * width;
  double y0 = f.held_at_floor ? 0.5 * (top + bottom) - 0.5 * height : top;
  x0 = std::clamp(x0, 0.0, size.width - width);
  y0 = std::clamp(y0, 0.0, size.height - height);
  const cv::Rect crop(static_cast<int>(std::lround(x0)), static_cast<int>(std::lround(y0)),
                      static_cast<int>(std::lround(width)), static_cast<int>(std::lround(height)));
  const cv::Rect c = crop & f.crop;
  for (const Face& face : faces) {
    if ((face.box & c) != face.box) {
      f.reason = "the whole picture: its faces do not fit one crop of the drawing's shape";
      return f;
    }
  }
  f.face_share = h / c.height;
  const double kept = o.mode == Framing::faces ? 1.0 : kMaxKeptArea;
  if (c.area() >= kept * size.area()) {
    char b[120];
    std::snprintf(b, sizeof b,
                  "the whole picture: the faces fill it already (%.0f %% of its height)",
                  100 * h / size.height);
    f.reason = b;
    f.face_share = h / size.height;
    return f;
  }
  f.cropped = true;
  f.crop = c;
  char b[220];
  std::snprintf(b, sizeof b,
                "head and shoulders of %zu %s: %dx%d px at (%d, %d), the %s %.0f %% of the "
                "height%s",
                faces.size(), faces.size() == 1 ? "face" : "faces", c.width, c.height, c.x, c.y,
                faces.size() == 1 ? "face" : "tallest face", 100 * f.face_share,
                f.held_at_floor ? " (no smaller, so that a pixel is at most a pen wide)" : "");
  f.reason = b;
  return f;
}

}  // namespace sketchbot::vision
