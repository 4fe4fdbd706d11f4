// Framing a portrait for the paper: the crop of a photo that shows its sitters head and
// shoulders, so that their faces fill a stated share of the drawing's height instead of
// 13–21 mm of a 80 mm table. docs/drawing-modes.md, "Framing".
//
// The crop holds every face found whole, with its hair above (0.75 of the tallest face's box)
// and its neck and shoulders below (1.1 of it), so that a single face's box is 35 % of its
// height; it has the drawing region's shape where the picture is wide enough (else the
// picture's width and that height), is centred on the faces across, starts a little above the
// highest head, and stays inside the picture. It is never so small that a pixel of the photo
// is wider than the pen on the paper (FrameOptions::min_height_px): a small face is then framed
// smaller than the share asked, not magnified into a blur. A crop that cannot hold every face, or
// that would keep 90 % of the picture anyway (a photo that is head and shoulders already), is not
// made: a crowd spread over the picture is so kept whole, and a group in part of it is framed
// whatever its number.
#pragma once

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "sketchbot/vision/faces.hpp"

namespace sketchbot::vision {

enum class Framing {
  automatic,  ///< frame a portrait's sitters, one or a group, unless the crop would keep 90 %
              ///< of the picture (the faces fill it already)
  faces,      ///< frame the faces wherever a crop is smaller than the picture
  whole,      ///< the whole picture, as it is
};
const char* to_string(Framing f);

struct FrameOptions {
  Framing mode = Framing::automatic;
  /// The share of the drawing's height a single face's box fills (a group: its tallest face,
  /// at most this).
  double face_share = 0.35;
  /// The crop is at least this many pixels tall (as far as the picture allows), so that a
  /// small face is not magnified into a blur: plan_frame.cpp sets it to the drawing's height
  /// over the pen's width, so that one pixel of the photo is at most one pen wide on the paper.
  /// 0: no floor.
  double min_height_px = 0;
};

struct Frame {
  Framing mode = Framing::automatic;  ///< as asked
  bool cropped = false;
  cv::Rect crop;               ///< in the picture's pixels (the whole picture when not cropped)
  std::string reason;          ///< why, or why not
  double face_share = 0;       ///< the tallest face's box over the crop's height
  bool held_at_floor = false;  ///< the crop was made taller by FrameOptions::min_height_px
};

/// The frame of a picture of `size` whose faces (in its pixels) are `faces`, for a drawing
/// region `aspect` = width / height.
Frame frame_faces(cv::Size size, const std::vector<Face>& faces, double aspect,
                  const FrameOptions& o);

}  // namespace sketchbot::vision
