// A portrait framed to its faces before the budget's fit (plan_job.hpp, framing.hpp).
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/plan_job.hpp"

namespace sketchbot::vision::plan_job {

namespace {

// The picture's longer side at `side` pixels (0: as it is), as load_grayscale scales it.
cv::Mat scaled(const cv::Mat& gray, int side) {
  if (side <= 0) return gray.clone();
  const double s = static_cast<double>(side) / std::max(gray.cols, gray.rows);
  cv::Mat out;
  cv::resize(gray, out,
             cv::Size(std::max(1, static_cast<int>(std::lround(gray.cols * s))),
                      std::max(1, static_cast<int>(std::lround(gray.rows * s)))),
             0, 0, s < 1.0 ? cv::INTER_AREA : cv::INTER_LINEAR);
  return out;
}

}  // namespace

Result<> frame_portrait(const PlanRequest& r, const PrepareFn& from_image,
                        const std::string& image_name, PlanResult& res) {
  const Prepared first = res.main.prep;
  if (first.mode != TraceMode::portrait) return ok();
  const cv::Mat src = res.in.img.source.empty() ? res.in.img.gray : res.in.img.source;
  const double s = static_cast<double>(res.in.img.gray.cols) / src.cols;
  std::vector<Face> faces;
  for (const Face& f : first.faces) faces.push_back(f.mapped(1 / s));
  const kinematics::TableRegion& rg = res.tg.po.region;
  const double aspect = (rg.x_max_m - rg.x_min_m) / (rg.y_max_m - rg.y_min_m);
  FrameOptions fo = r.frame;
  // A pixel of the photo no wider than the pen on the paper (framing.hpp).
  const double pen_m = res.tg.po.tone.pen_width_m;
  if (pen_m > 0) fo.min_height_px = (rg.y_max_m - rg.y_min_m) / pen_m;
  res.frame = frame_faces(src.size(), faces, aspect, fo);
  if (!res.frame->cropped) return ok();
  const cv::Rect c = res.frame->crop;
  res.in.img.source = src(c).clone();
  res.in.img.gray = scaled(res.in.img.source, r.size_px);
  const double s2 = static_cast<double>(res.in.img.gray.cols) / c.width;
  // The crop is the picture from here on, for the budget's fit too: its own pixels are where
  // the finer work on the faces (their glasses) is done.
  res.tg.po.face_source = res.in.img.source;
  PrepareOptions po = res.tg.po;
  po.mode = TraceMode::portrait;
  po.faces_given.emplace();
  for (const Face& f : faces) po.faces_given->push_back(f.mapped(s2, cv::Point2d(c.x, c.y) * s2));
  auto again = pipeline(from_image, po, res, image_name);
  if (!again) return fail(r.image + ": framed to its faces: " + again.error());
  again->prep.mode_reason = first.mode_reason + "; framed to " + res.frame->reason;
  again->prep.faces_note = first.faces_note;
  again->prep.ms.faces_ms = first.ms.faces_ms;
  res.main = std::move(*again);
  return ok();
}

}  // namespace sketchbot::vision::plan_job
