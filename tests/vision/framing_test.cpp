// Framing a portrait (vision/framing.hpp): the crop's geometry on faces placed by hand, and the
// bundled photos through sketch-plan's job.
#include <CppUTest/TestHarness.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "sketchbot/vision/framing.hpp"
#include "sketchbot/vision/plan_job.hpp"
#include "support/json.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::vision;

namespace {

Face face_at(int x, int y, int side) {
  Face f;
  f.box = cv::Rect(x, y, side, side);
  f.kind = "landmarks";
  return f;
}

bool holds(const cv::Rect& crop, const std::vector<Face>& faces) {
  for (const Face& f : faces)
    if ((f.box & crop) != f.box) return false;
  return true;
}

}  // namespace

TEST_GROUP(Framing){};

TEST(Framing, OneSitterInAWidePhotoIsHeadAndShouldersInTheDrawingsShape) {
  const std::vector<Face> faces = {face_at(600, 200, 100)};
  const Frame f = frame_faces({1600, 1000}, faces, 1.5, {});
  CHECK(f.cropped);
  CHECK(holds(f.crop, faces));
  DOUBLES_EQUAL(0.35, f.face_share, 0.01);                         // the face 35 % of the height
  DOUBLES_EQUAL(1.5, double(f.crop.width) / f.crop.height, 0.02);  // the region's shape
  // Hair above (75 px), neck and shoulders below (110 px and more), centred across.
  LONGS_EQUAL(125, f.crop.y);
  DOUBLES_EQUAL(650, f.crop.x + f.crop.width / 2.0, 1);
  STRCMP_CONTAINS("head and shoulders of 1 face", f.reason.c_str());
}

TEST(Framing, APhotoThatIsHeadAndShouldersAlreadyIsKeptWhole) {
  // hopper.jpg: 341 x 400, her face's box 139 px from y 87.
  const Frame f = frame_faces({341, 400}, {face_at(103, 87, 139)}, 1.5, {});
  CHECK_FALSE(f.cropped);
  STRCMP_CONTAINS("fill it already", f.reason.c_str());
  LONGS_EQUAL(341, f.crop.width);
}

TEST(Framing, AGroupOfAnyNumberIsFramedAndACrowdOverThePictureKeptWhole) {
  std::vector<Face> group = {face_at(300, 300, 60), face_at(420, 320, 55), face_at(560, 290, 64)};
  const Frame g = frame_faces({1400, 1000}, group, 1.5, {});
  CHECK(g.cropped);
  CHECK(holds(g.crop, group));
  CHECK(g.face_share <= 0.36 && g.face_share > 0.2);
  // Seven in a row across the middle (a team photo): framed, every face whole.
  std::vector<Face> row;
  for (int k = 0; k < 7; ++k) row.push_back(face_at(100 + 150 * k, 400, 50));
  const Frame r = frame_faces({1400, 1000}, row, 1.5, {});
  CHECK(r.cropped);
  CHECK(holds(r.crop, row));
  STRCMP_CONTAINS("head and shoulders of 7 faces", r.reason.c_str());
  // A crowd over the whole picture: a crop holding them keeps nearly all of it, so auto draws
  // it whole, and faces crops the little it can.
  std::vector<Face> crowd;
  for (int k = 0; k < 5; ++k)
    for (int j = 0; j < 4; ++j) crowd.push_back(face_at(20 + 330 * k, 30 + 260 * j, 60));
  const Frame c = frame_faces({1400, 1000}, crowd, 1.5, {});
  CHECK_FALSE(c.cropped);
  STRCMP_CONTAINS("fill it already", c.reason.c_str());
  FrameOptions faces;
  faces.mode = Framing::faces;
  const Frame cf = frame_faces({1400, 1000}, crowd, 1.5, faces);
  CHECK(cf.cropped);
  CHECK(holds(cf.crop, crowd));
  CHECK(cf.crop.area() < 1400 * 1000);
  FrameOptions whole;
  whole.mode = Framing::whole;
  const Frame w = frame_faces({1400, 1000}, group, 1.5, whole);
  CHECK_FALSE(w.cropped);
  DOUBLES_EQUAL(0.064, w.face_share, 1e-9);  // the tallest face over the picture's height
  CHECK_FALSE(frame_faces({1400, 1000}, {}, 1.5, {}).cropped);
}

TEST(Framing, ACropNeverCutsAFaceAtThePicturesEdge) {
  // A face in the top left corner, and one at the bottom right: the crop moves inside the
  // picture and still holds them whole.
  for (const Face& face : {face_at(0, 0, 80), face_at(1510, 910, 90)}) {
    const Frame f = frame_faces({1600, 1000}, {face}, 1.5, {});
    CHECK(f.cropped);
    CHECK(holds(f.crop, {face}));
    CHECK((f.crop & cv::Rect(0, 0, 1600, 1000)) == f.crop);
  }
}

TEST(Framing, ATinyFaceIsFramedNoSmallerThanThePenCanDraw) {
  // A face 40 px tall (its eyes some 15 px apart) in a 1600 x 1000 photo. At 35 % of the
  // height the crop would be 114 px tall: on an 80 mm drawing a pixel would be 0.7 mm, wider
  // than a 0.5 mm pen, and the face a blur. With the floor the crop is 160 px tall (a pixel
  // 0.5 mm), the face smaller than asked but whole and in the middle.
  const std::vector<Face> faces = {face_at(800, 500, 40)};
  const Frame blur = frame_faces({1600, 1000}, faces, 1.5, {});
  CHECK(blur.cropped);
  CHECK(blur.crop.height < 120);
  FrameOptions o;
  o.min_height_px = 160;
  const Frame f = frame_faces({1600, 1000}, faces, 1.5, o);
  CHECK(f.cropped);
  CHECK(f.held_at_floor);
  LONGS_EQUAL(160, f.crop.height);
  CHECK(holds(f.crop, faces));
  DOUBLES_EQUAL(0.25, f.face_share, 0.01);
  STRCMP_CONTAINS("a pixel is at most a pen wide", f.reason.c_str());
  // A floor the picture cannot give (a small photo): the whole picture, not a magnified part.
  o.min_height_px = 960;
  const Frame small = frame_faces({800, 500}, {face_at(400, 250, 40)}, 1.5, o);
  CHECK_FALSE(small.cropped);
  // A face that fills its share already is not touched by the floor.
  o.min_height_px = 160;
  const Frame big = frame_faces({1600, 1000}, {face_at(600, 200, 100)}, 1.5, o);
  CHECK_FALSE(big.held_at_floor);
}

TEST(Framing, ASmallFaceInAPhotoIsFoundAndNotCroppedToABlur) {
  // Eileen Collins scaled to 40 % (her eyes some 15 px apart) on a plain 1200 x 800 ground,
  // as a sitter far from the camera: she is found, and the crop is at least the drawing's
  // height over the pen's width in pixels.
  const cv::Mat astronaut = cv::imread(test::source("examples/images/astronaut.jpg"));
  CHECK(!astronaut.empty());
  cv::Mat small;
  cv::resize(astronaut, small, {}, 0.4, 0.4, cv::INTER_AREA);
  cv::Mat photo(800, 1200, CV_8UC3, cv::Scalar(150, 150, 150));
  small.copyTo(photo(cv::Rect(500, 300, small.cols, small.rows)));
  const std::string path = test::temp_dir("framing-tiny") + "/far.png";
  CHECK(cv::imwrite(path, photo));
  PlanRequest r;
  r.image = path;
  r.time_budget_s = 0;
  r.prep.mode = TraceMode::portrait;
  auto res = run_plan_job(r);
  CHECK_TEXT(res.ok(), res ? "" : res.error().c_str());
  CHECK(res->frame.has_value());
  CHECK_TEXT(res->frame->cropped, res->frame->reason.c_str());
  const auto& rg = res->tg.po.region;
  const double floor_px = (rg.y_max_m - rg.y_min_m) / r.prep.tone.pen_width_m;
  const auto& crop = res->main.plan.source.crop_px;
  CHECK(crop.has_value());
  CHECK((*crop)[3] >= floor_px - 1);
  // Her face (in the photo about x 556-586, y 324-356) is in the crop.
  const cv::Rect c((*crop)[0], (*crop)[1], (*crop)[2], (*crop)[3]);
  CHECK(c.contains({560, 328}) && c.contains({584, 354}));
  CHECK(res->frame->held_at_floor);
}

TEST(Framing, TwoSittersSideBySideAreFramedTogetherAndBothRead) {
  // Grace Hopper and Eileen Collins side by side, as a group of two: both faces are found,
  // the crop holds both, both read in the drawing (our check and the witness), and Hopper
  // keeps her glasses.
  const cv::Mat hopper = cv::imread(test::source("examples/images/hopper.jpg"));
  const cv::Mat astronaut = cv::imread(test::source("examples/images/astronaut.jpg"));
  CHECK(!hopper.empty() && !astronaut.empty());
  cv::Mat photo(400, hopper.cols + astronaut.cols, CV_8UC3, cv::Scalar(150, 150, 150));
  hopper.copyTo(photo(cv::Rect(0, 0, hopper.cols, hopper.rows)));
  astronaut.copyTo(photo(cv::Rect(hopper.cols, 0, astronaut.cols, astronaut.rows)));
  const std::string path = test::temp_dir("framing-two") + "/two.png";
  CHECK(cv::imwrite(path, photo));
  PlanRequest r;
  r.image = path;
  r.time_budget_s = 0;
  auto res = run_plan_job(r);  // auto mode: a photo with people is a portrait
  CHECK_TEXT(res.ok(), res ? "" : res.error().c_str());
  CHECK(res->main.prep.mode == TraceMode::portrait);
  LONGS_EQUAL(2, static_cast<long>(res->main.prep.faces.size()));
  CHECK(res->frame.has_value());
  CHECK(res->main.faces_read.has_value());
  LONGS_EQUAL(2, res->main.faces_read->read);
  // Grace Hopper's glasses, traced on the crop's own pixels.
  LONGS_EQUAL(1, res->main.prep.features.glasses);
  CHECK(res->main.faces_witness.has_value());
  CHECK(res->main.faces_witness->read_count() >= 2);
}

TEST(Framing, TheAstronautIsFramedAndThePlanSaysWhere) {
  PlanRequest r;
  r.image = sketchbot::test::source("examples/images/astronaut.jpg");
  r.time_budget_s = 0;
  r.prep.mode = TraceMode::portrait;
  auto res = run_plan_job(r);
  CHECK_TEXT(res.ok(), res ? "" : res.error().c_str());
  CHECK(res->frame && res->frame->cropped);
  const auto& crop = res->main.plan.source.crop_px;
  CHECK(crop.has_value());
  // Eileen Collins's face (by hand: eyes to chin about x 140-215, y 60-140 of 400 x 400) is in
  // the crop, which is well under the whole picture.
  const cv::Rect c((*crop)[0], (*crop)[1], (*crop)[2], (*crop)[3]);
  CHECK(c.contains({150, 70}) && c.contains({205, 135}));
  CHECK(c.area() < 0.5 * 400 * 400);
  DOUBLES_EQUAL(0.35, res->frame->face_share, 0.02);
  STRCMP_CONTAINS("framed to head and shoulders", res->main.prep.mode_reason.c_str());
  const std::string json = plan_report_json(r, *res);
  CHECK(test::json_number(json, "framing.face_share") > 0.3);
  r.frame.mode = Framing::whole;
  auto whole = run_plan_job(r);
  CHECK(whole.ok());
  CHECK_FALSE(whole->main.plan.source.crop_px.has_value());
}
