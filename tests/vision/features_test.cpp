// A face's features as lines (vision/features.hpp), and the rest kept off them.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <string>

#include "sketchbot/vision/features.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/plan_job.hpp"
#include "support/process.hpp"

using namespace sketchbot::vision;

namespace {

Face hoppers_face() {
  auto img = load_grayscale(sketchbot::test::source("examples/images/hopper.jpg"));
  auto found = detect_faces(img->gray);
  if (!found || found->faces.size() != 1) FAIL("hopper.jpg: one face expected");
  return found->faces.front();
}

Face only_face(const cv::Mat& gray, const char* what) {
  auto found = detect_faces(gray);
  if (!found || found->faces.size() != 1) FAIL((std::string(what) + ": one face expected").c_str());
  return found->faces.front();
}

cv::Point2d eye_centre(const Face& f, int first) {
  cv::Point2d c(0, 0);
  for (int k = first; k < first + 6; ++k) c += cv::Point2d(f.landmarks[std::size_t(k)]) / 6.0;
  return c;
}

// The mean distance of a rim's points from an ellipse centred at c (half axes a, b), over d.
double off_ellipse(const Polyline& rim, cv::Point2d c, double a, double b, double d) {
  double sum = 0;
  for (const cv::Point2d& p : rim.points) {
    const cv::Point2d v = p - c;
    const double r = std::hypot(v.x, v.y), t = std::atan2(v.y, v.x);
    const double re = a * b / std::hypot(b * std::cos(t), a * std::sin(t));
    sum += std::abs(r - re);
  }
  return sum / static_cast<double>(rim.points.size()) / d;
}

Polyline line(cv::Point2d a, cv::Point2d b) {
  Polyline l;
  l.points = {a, b};
  return l;
}

}  // namespace

TEST_GROUP(Features){};

TEST(Features, EveryPartOfTheFaceIsASmoothLineOnTheFace) {
  const Face f = hoppers_face();
  FeatureStats st;
  const Polylines lines = feature_lines({f}, 2.0, &st);  // a 2 px pen: eyes 55 px apart
  // Jaw, two brows, two eyes, nose bridge, nostrils, lips, their parting, two irises.
  LONGS_EQUAL(1, st.faces);
  CHECK(st.lines >= 9 && st.lines <= 11);
  LONGS_EQUAL(st.lines, lines.size());
  cv::Rect around = f.box;
  around -= cv::Point(f.box.width / 4, f.box.height / 4);
  around += cv::Size(f.box.width / 2, f.box.height / 2);
  int loops = 0;
  for (const Polyline& l : lines) {
    loops += l.closed ? 1 : 0;
    for (std::size_t i = 0; i < l.points.size(); ++i) {
      CHECK(around.contains(cv::Point(int(l.points[i].x), int(l.points[i].y))));
      // Sampled every half pixel or so: no corner of the landmarks' polygon shows.
      if (i > 0)
        CHECK(std::hypot(l.points[i].x - l.points[i - 1].x, l.points[i].y - l.points[i - 1].y) <
              1.0);
    }
  }
  CHECK(loops >= 3);  // the eyes and the lips
  // With a pen too wide for the small parts, only the jaw, the brows and the eye openings.
  CHECK_EQUAL(5u, feature_lines({f}, 12.0).size());
  // Less of the face for a short budget: jaw, brows, eyes and the lips' parting; then no brows.
  CHECK_EQUAL(6u, feature_lines({f}, 2.0, nullptr, FeatureDetail::reduced).size());
  const Polylines least = feature_lines({f}, 2.0, nullptr, FeatureDetail::least);
  CHECK_EQUAL(4u, least.size());
  CHECK(least[0].length() > least[1].length());  // the jaw first, longest
  // A face without landmarks (the cascades') has no features.
  Face boxed;
  boxed.box = f.box;
  CHECK(feature_lines({boxed}, 2.0).empty());
}

TEST(Features, GlassesAreTracedWhereTheyAreAndNotWhereTheyAreNot) {
  // Grace Hopper wears glasses: two rims, each round its eye, and the bridge.
  auto hopper = load_grayscale(sketchbot::test::source("examples/images/hopper.jpg"));
  const Face h = only_face(hopper->gray, "hopper.jpg");
  const Polylines g = glasses_lines(hopper->gray, h);
  LONGS_EQUAL(3, g.size());
  const double d = h.eye_distance_px();
  for (int k = 0; k < 2; ++k) {
    CHECK(g[std::size_t(k)].closed);
    const cv::Point2d c = eye_centre(h, k == 0 ? 36 : 42);
    for (const cv::Point2d& p : g[std::size_t(k)].points) {
      const double r = std::hypot(p.x - c.x, p.y - c.y);
      CHECK(r > 0.2 * d && r < 0.75 * d);
    }
  }
  // Eileen Collins and the camera man wear none.
  for (const char* name : {"examples/images/astronaut.jpg", "examples/images/camera.jpg"}) {
    auto img = load_grayscale(sketchbot::test::source(name));
    CHECK_TEXT(glasses_lines(img->gray, only_face(img->gray, name)).empty(), name);
  }
  // Rims drawn on her photo (dark ellipses round her eyes, 0.42 x 0.32 eye distances): found,
  // and traced along the drawn rings within 0.05 eye distances.
  auto img = load_grayscale(sketchbot::test::source("examples/images/astronaut.jpg"));
  const Face a = only_face(img->gray, "astronaut.jpg");
  const double da = a.eye_distance_px();
  cv::Mat drawn = img->gray.clone();
  for (int first : {36, 42})
    cv::ellipse(drawn, cv::Point(eye_centre(a, first)), cv::Size(int(0.42 * da), int(0.32 * da)), 0,
                0, 360, cv::Scalar(30), 2, cv::LINE_AA);
  const Polylines rims = glasses_lines(drawn, a);
  CHECK_EQUAL(3u, rims.size());
  for (int k = 0; k < 2; ++k) {
    const double off = off_ellipse(rims[std::size_t(k)], eye_centre(a, k == 0 ? 36 : 42),
                                   int(0.42 * da), int(0.32 * da), da);
    CHECK_TEXT(off < 0.05, std::to_string(off).c_str());
  }
}

namespace {

// A head painted round Eileen Collins's landmarks, at known places: the skin (grey 175) over
// the jaw's polygon and up to a straight hairline 0.7 eye distances above the brows, the hair
// (grey 60, or skin again for a bald head) to an ellipse round it, the background (225) beyond.
struct PaintedHead {
  cv::Mat gray;
  std::vector<cv::Point> skin;  // the skin's polygon
  double hairline_y = 0;
  cv::Point2d centre;
  double a = 0, b = 0;  // the head's half axes
};

PaintedHead paint_head(const Face& f, cv::Size size, bool bald) {
  PaintedHead h;
  const double d = f.eye_distance_px();
  double brow_top = 1e9;
  for (int k = 17; k <= 26; ++k)
    brow_top = std::min<double>(brow_top, f.landmarks[std::size_t(k)].y);
  h.hairline_y = brow_top - 0.7 * d;
  const cv::Point2d eyes = (eye_centre(f, 36) + eye_centre(f, 42)) * 0.5;
  h.centre = eyes;
  h.a = 1.45 * d;
  h.b = eyes.y - (h.hairline_y - 0.5 * d);
  h.gray = cv::Mat(size, CV_8UC1, cv::Scalar(225));
  cv::ellipse(h.gray, cv::Point(h.centre), cv::Size(int(h.a), int(h.b)), 0, 0, 360,
              cv::Scalar(bald ? 175 : 60), -1, cv::LINE_AA);
  std::vector<cv::Point> skin;
  for (int k = 0; k <= 16; ++k) skin.emplace_back(f.landmarks[std::size_t(k)]);
  skin.emplace_back(int(f.landmarks[16].x), int(h.hairline_y));
  skin.emplace_back(int(f.landmarks[0].x), int(h.hairline_y));
  cv::fillPoly(h.gray, std::vector<std::vector<cv::Point>>{skin}, cv::Scalar(175), cv::LINE_AA);
  h.skin = skin;
  cv::Mat noise(size, CV_8UC1);
  cv::randn(noise, 0, 4);
  h.gray += noise;  // the skin's and the hair's own texture, a little
  return h;
}

// Over lines' points: the mean and the largest distance from an ellipse (along the radius),
// over d.
std::pair<double, double> off_ellipse(const Polylines& ls, cv::Point2d c, double a, double b,
                                      double d) {
  double worst = 0, sum = 0;
  int n = 0;
  for (const Polyline& l : ls)
    for (const cv::Point2d& p : l.points) {
      const cv::Point2d v = p - c;
      const double r = std::hypot(v.x, v.y), t = std::atan2(v.y, v.x);
      const double off = std::abs(r - a * b / std::hypot(b * std::cos(t), a * std::sin(t))) / d;
      worst = std::max(worst, off);
      sum += off;
      ++n;
    }
  return {n > 0 ? sum / n : 1e9, worst};
}

}  // namespace

TEST(Features, TheHairlineAndTheHeadsOutlineAreTracedWhereTheyArePainted) {
  auto img = load_grayscale(sketchbot::test::source("examples/images/astronaut.jpg"));
  const Face f = only_face(img->gray, "astronaut.jpg");
  const double d = f.eye_distance_px();
  const PaintedHead h = paint_head(f, img->gray.size(), false);
  const HairLines hair = hair_lines(h.gray, f);
  // The hairline, one line from temple to temple: along the painted skin's edge, 0.03 eye
  // distances off it in the mean and 0.06 at most (but for the temples' corners, which a smooth
  // line through rays 6 degrees apart rounds), and across the whole forehead.
  CHECK_EQUAL(1u, hair.hairline.size());
  double left = 1e9, right = -1e9, sum = 0;
  const cv::Point2d corners[] = {{f.landmarks[0].x, h.hairline_y},
                                 {f.landmarks[16].x, h.hairline_y}};
  for (const cv::Point2d& p : hair.hairline[0].points) {
    const double off = std::abs(cv::pointPolygonTest(h.skin, cv::Point2f(p), true)) / d;
    const bool corner = cv::norm(p - corners[0]) < 0.25 * d || cv::norm(p - corners[1]) < 0.25 * d;
    CHECK_TEXT(off < (corner ? 0.15 : 0.06), std::to_string(off).c_str());
    sum += off;
    if (std::abs(p.y - h.hairline_y) < 0.06 * d) {
      left = std::min(left, p.x);
      right = std::max(right, p.x);
    }
  }
  const double mean_off = sum / static_cast<double>(hair.hairline[0].points.size());
  CHECK_TEXT(mean_off < 0.03, std::to_string(mean_off).c_str());
  CHECK(left < f.landmarks[0].x + 0.2 * d && right > f.landmarks[16].x - 0.2 * d);
  // The head's outline: the hair's ellipse, 0.03 eye distances off in the mean, 0.1 at most.
  CHECK(!hair.outline.empty());
  const auto [off, worst] = off_ellipse(hair.outline, h.centre, h.a, h.b, d);
  CHECK_TEXT(off < 0.03 && worst < 0.1,
             (std::to_string(off) + " " + std::to_string(worst)).c_str());
  // A bald head: no hair, so the skin ends at the head's outline. The sides are found as the
  // hairline; over the top, further than a forehead reaches, as the outline. Together they are
  // the painted ellipse, over the top too.
  const PaintedHead bald = paint_head(f, img->gray.size(), true);
  HairLines none = hair_lines(bald.gray, f);
  CHECK(!none.hairline.empty());
  Polylines skin_end = none.hairline;
  skin_end.insert(skin_end.end(), none.outline.begin(), none.outline.end());
  const auto [bald_off, bald_worst] = off_ellipse(skin_end, bald.centre, bald.a, bald.b, d);
  CHECK_TEXT(bald_off < 0.03 && bald_worst < 0.1,
             (std::to_string(bald_off) + " " + std::to_string(bald_worst)).c_str());
  bool top = false;
  for (const Polyline& l : skin_end)
    for (const cv::Point2d& p : l.points) top = top || std::abs(p.x - bald.centre.x) < 0.1 * d;
  CHECK(top);
  // On her photo: the fringe across her forehead, above the brows and below her hair's top,
  // which is outlined above it.
  const HairLines real = hair_lines(img->gray, f);
  CHECK(!real.hairline.empty() && !real.outline.empty());
  const cv::Point2d eyes = (eye_centre(f, 36) + eye_centre(f, 42)) * 0.5;
  double hair_top = 1e9, line_top = 1e9;
  for (const Polyline& l : real.hairline)
    for (const cv::Point2d& p : l.points)
      if (std::abs(p.x - eyes.x) < 0.3 * d) line_top = std::min(line_top, p.y);
  for (const Polyline& l : real.outline)
    for (const cv::Point2d& p : l.points)
      if (std::abs(p.x - eyes.x) < 0.3 * d) hair_top = std::min(hair_top, p.y);
  const double above_brows = (f.landmarks[19].y + f.landmarks[24].y) / 2 - line_top;
  CHECK_TEXT(above_brows > 0.2 * d && above_brows < 0.9 * d,
             std::to_string(above_brows / d).c_str());
  CHECK_TEXT(hair_top < line_top - 0.4 * d, std::to_string((line_top - hair_top) / d).c_str());
  // A face too small to hold a forehead's lines, and one without landmarks: none.
  Face boxed;
  boxed.box = f.box;
  CHECK(hair_lines(img->gray, boxed).hairline.empty());
  CHECK(hair_lines(img->gray, f.mapped(0.2)).hairline.empty());
}

TEST(Features, OtherLinesAreCutWhereTheyComeNearAFeature) {
  const Polylines keep = {line({50, 0}, {50, 100})};  // a vertical feature line
  // A line across it is cut in two, with a gap of at least the margin on each side; one far
  // from it is left as it is, and a loop far from it stays a loop.
  Polyline loop;
  loop.closed = true;
  loop.points = {{10, 10}, {20, 10}, {20, 20}, {10, 10}};
  const Polylines lines = {line({0, 40}, {100, 40}), line({0, 80}, {30, 80}), loop};
  const Polylines out = keep_off(lines, keep, 4, {100, 100}, 2);
  LONGS_EQUAL(4, out.size());
  const Polyline& left = out[0];
  const Polyline& right = out[1];
  CHECK(left.points.back().x <= 50 - 4 + 0.5);
  CHECK(right.points.front().x >= 50 + 4 - 0.5);
  DOUBLES_EQUAL(30, out[2].length(), 1e-9);
  CHECK(out[3].closed);
  // Nothing to keep off: the lines as given.
  LONGS_EQUAL(3, keep_off(lines, {}, 4, {100, 100}, 2).size());
}

TEST(Features, TheDrawingReadsAsTheFaceAndNotOnceTheFaceIsTakenOut) {
  // Eileen Collins, framed and drawn with her features: our finder finds her face again in
  // the drawing as the pen draws it. The same drawing without the strokes over her face reads
  // as no one.
  PlanRequest r;
  r.image = sketchbot::test::source("examples/images/astronaut.jpg");
  r.prep.mode = TraceMode::portrait;
  r.time_budget_s = 0;
  auto res = run_plan_job(r);
  CHECK_TEXT(res.ok(), res ? "" : res.error().c_str());
  const Prepared& p = res->main.prep;
  CHECK(res->main.faces_read.has_value());
  LONGS_EQUAL(1, res->main.faces_read->read);
  CHECK(res->main.faces_read->faces.front().landmark_error < 0.25);
  // Every stroke with a point inside the face's box, gone.
  const cv::Rect face = p.faces.front().box;
  Polylines rest;
  for (const Polyline& l : p.strokes) {
    bool inside = false;
    for (const cv::Point2d& q : l.points) {
      const double u = (q.x - p.map.x0) / p.map.sx, v = (q.y - p.map.y0) / p.map.sy;
      inside = inside || face.contains(cv::Point(int(u), int(v)));
    }
    if (!inside) rest.push_back(l);
  }
  CHECK(rest.size() < p.strokes.size());
  auto without = check_faces_read(rest, p.map, res->in.img.gray.size(), p.faces, 0.0005);
  CHECK(without.ok());
  LONGS_EQUAL(0, without->read);
  // The independent witness (Haar cascades) agrees both ways: it finds her face on the photo
  // and in the drawing, and not in the drawing without it.
  CHECK(res->main.faces_witness.has_value());
  LONGS_EQUAL(1, static_cast<long>(res->main.faces_witness->photo.size()));
  LONGS_EQUAL(1, res->main.faces_witness->read_count());
  const cv::Size size = res->in.img.gray.size();
  auto w = witness_faces_read(seen_drawing(rest, p.map, size, 0.0005), res->in.img.gray, size);
  CHECK_TEXT(w.ok(), w ? "" : w.error().c_str());
  LONGS_EQUAL(1, static_cast<long>(w->photo.size()));
  LONGS_EQUAL(0, w->read_count());
}

TEST(Features, TheWitnessFindsNoFaceOnBlankPaperAndSaysWhereItsCascadesAre) {
  const cv::Mat paper(240, 360, CV_8UC1, cv::Scalar(255));
  auto w = witness_faces_read(paper, paper, paper.size());
  CHECK_TEXT(w.ok(), w ? "" : w.error().c_str());
  CHECK(w->photo.empty());
  LONGS_EQUAL(0, w->in_drawing);
  STRCMP_CONTAINS("haarcascade_frontalface_alt2.xml", w->detector.c_str());
}
