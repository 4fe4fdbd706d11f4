// Tone by hatching and portraits: the pen model on flat tones, directions along the picture's
// flow, zig-zag links inside their region, the reference grid, the self-check's measures, and
// the face cascades on the bundled photos.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "sketchbot/vision/faces.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "sketchbot/vision/tone.hpp"
#include "sketchbot/vision/tone_check.hpp"
#include "support/process.hpp"

using namespace sketchbot::vision;

namespace {

constexpr double kMPerPx = 0.08 / 300;  // a 300 px picture drawn 80 mm wide

cv::Mat flat(double darkness, int side = 300) {
  return cv::Mat(side, side, CV_8UC1,
                 cv::Scalar(static_cast<double>(std::lround(255 * (1 - darkness)))));
}

// The pen's mean cover of `lines` (image pixels) inside the central half of the picture.
double drawn_darkness(const Polylines& lines, cv::Size size) {
  const sketchbot::kinematics::ImageToTable map{kMPerPx, kMPerPx, 0, 0};
  Polylines m = lines;
  for (Polyline& l : m)
    for (cv::Point2d& p : l.points) p *= kMPerPx;
  const cv::Mat cover = render_cover(m, map, size, 0.0005, 8);
  const cv::Rect mid(cover.cols / 4, cover.rows / 4, cover.cols / 2, cover.rows / 2);
  return cv::mean(cover(mid))[0];
}

// The darkness a place under k layers has, for the layers the target darkness d calls for.
double model_darkness(double d, const ToneOptions& o) {
  // The pen model by hand: every layer adds up to its cover c, 1 − ∏(1 − cᵢ), the partial one
  // spaced to make up the rest of d; a layer is drawn where it would cover at least 0.2.
  double white = 1;
  for (int i = 1; i <= o.layers; ++i) {
    const double need = 1 - (1 - d) / white;  // the cover this layer would need
    if (need < std::min(0.2, o.layer_cover)) break;
    white *= 1 - std::min(need, o.layer_cover);
  }
  return 1 - white;
}

cv::Point2d unit(const cv::Point2d& d) {
  return d / cv::norm(d);
}

}  // namespace

TEST_GROUP(Tone){};

TEST(Tone, AFlatToneIsDrawnAsDarkAsThePenModelSays) {
  const ToneOptions o;
  for (double d : {0.25, 0.4, 0.55, 0.7, 0.9}) {
    ToneStats st;
    const Polylines lines = hatch_tone(flat(d), kMPerPx, o, &st);
    const double drawn = drawn_darkness(lines, {300, 300});
    const double model = model_darkness(d, o);
    // The streamlines are spaced between a whole and half a pitch, and links add a little.
    DOUBLES_EQUAL(model, drawn, 0.05);
    // The tone itself, not a grid's over-inking (6 layers reach 0.96).
    DOUBLES_EQUAL(d, drawn, 0.05);
  }
}

// A face's light share is paper (here a half), its dark part and everything outside it keep
// their tone.
TEST(Tone, AFacesLighterHalfIsLeftAsPaper) {
  cv::Mat img(300, 300, CV_8UC1);
  for (int y = 0; y < img.rows; ++y)  // darkness 0.1 at the top to 0.7 at the bottom
    img.row(y).setTo(cv::Scalar(std::round(255 * (1 - (0.1 + 0.6 * y / 299.0)))));
  ToneOptions o;
  o.tone_blur_m = 0;
  const cv::Rect face(100, 100, 100, 100);
  // The default share, 0.7: the face's lightest 70 % (its rows to y 170) is paper.
  const cv::Mat seventy = target_darkness(img, kMPerPx, o, {face});
  DOUBLES_EQUAL(0.0, cv::mean(seventy(cv::Rect(120, 110, 60, 55)))[0], 0.01);
  CHECK(cv::mean(seventy(cv::Rect(120, 178, 60, 12)))[0] > 0.4);
  o.face_highlights = 0.5;
  const cv::Mat plain = target_darkness(img, kMPerPx, o);
  const cv::Mat with = target_darkness(img, kMPerPx, o, {face});
  // Inside the box (away from its soft edge): the upper, lighter half is paper.
  const cv::Rect upper(120, 110, 60, 35), lower(120, 155, 60, 35);
  DOUBLES_EQUAL(0.0, cv::mean(with(upper))[0], 0.01);
  DOUBLES_EQUAL(cv::mean(plain(lower))[0], cv::mean(with(lower))[0], 1e-6);
  // Far outside the face, nothing changed.
  const cv::Rect away(0, 250, 300, 50);
  DOUBLES_EQUAL(cv::mean(plain(away))[0], cv::mean(with(away))[0], 1e-6);
  // A darker face (any skin, any light): still its own lighter half.
  cv::Mat dark_img = img - 60;
  const cv::Mat dark = target_darkness(dark_img, kMPerPx, o, {face});
  DOUBLES_EQUAL(0.0, cv::mean(dark(upper))[0], 0.01);
  CHECK(cv::mean(dark(lower))[0] > 0.6);
  // And the hatching draws nothing on it.
  const Polylines lines = hatch_tone(img, kMPerPx, o, nullptr, {}, {face});
  int in_upper = 0;
  for (const Polyline& l : lines)
    for (const cv::Point2d& p : l.points) in_upper += upper.contains(cv::Point(p)) ? 1 : 0;
  LONGS_EQUAL(0, in_upper);
  o.face_highlights = 0;
  DOUBLES_EQUAL(cv::mean(plain(upper))[0],
                cv::mean(target_darkness(img, kMPerPx, o, {face})(upper))[0], 1e-6);
}

TEST(Tone, PaperLighterThanTheLightestLayerStaysWhite) {
  const ToneOptions o;
  const double d = 0.18;  // a first layer this light would be lines 2.8 mm apart
  CHECK(hatch_tone(flat(d), kMPerPx, o).empty());
  CHECK(hatch_tone(flat(0.0), kMPerPx, o).empty());
}

TEST(Tone, TheFirstLayerRunsAlongThePicturesEdgesAndTheSecondAcross) {
  // Stripes at 30°: brightness varies across them, so the edges (and the flow) run at 30°.
  cv::Mat img(300, 300, CV_8UC1);
  const double a = 30 * M_PI / 180;
  const cv::Point2d along(std::cos(a), std::sin(a)), across(-std::sin(a), std::cos(a));
  for (int y = 0; y < img.rows; ++y)
    for (int x = 0; x < img.cols; ++x) {
      const double s = (x * across.x + y * across.y) / 40.0;
      img.at<std::uint8_t>(y, x) = static_cast<std::uint8_t>(100 + 40 * std::sin(2 * M_PI * s));
    }
  for (int layers : {1, 2}) {
    ToneOptions o;
    o.layers = layers;
    o.link = false;
    const Polylines lines = hatch_tone(img, kMPerPx, o);
    CHECK(!lines.empty());
    double along_sum = 0, len_sum = 0;
    for (const Polyline& l : lines)
      for (std::size_t i = 1; i < l.points.size(); ++i) {
        const cv::Point2d d = l.points[i] - l.points[i - 1];
        const double len = cv::norm(d);
        if (len <= 0) continue;
        along_sum += std::abs(unit(d).dot(along)) * len;
        len_sum += len;
      }
    const double mean_cos = along_sum / len_sum;
    if (layers == 1)
      CHECK_TRUE(mean_cos > 0.95);  // along the stripes
    else
      CHECK_TRUE(mean_cos < 0.85);  // the second layer crosses them
  }
}

TEST(Tone, ZigZagLinksStayInsideTheirRegionAndCutTheStrokes) {
  cv::Mat img(300, 300, CV_8UC1, cv::Scalar(255));
  cv::rectangle(img, {50, 50}, {249, 249}, cv::Scalar(150), cv::FILLED);  // 0.41: one layer
  // A flow given, level everywhere: the region's edges would otherwise bend the lines along
  // them (concentric squares, which is what the picture's flow asks for).
  const cv::Mat level(img.size(), CV_32FC1, cv::Scalar(0));
  ToneOptions o;
  ToneStats linked, unlinked;
  const Polylines a = hatch_tone(img, kMPerPx, o, &linked, level);
  o.link = false;
  const Polylines b = hatch_tone(img, kMPerPx, o, &unlinked, level);
  CHECK(linked.links > 0);
  LONGS_EQUAL(static_cast<long>(b.size()), static_cast<long>(a.size() + linked.links));
  CHECK(a.size() * 2 < b.size());
  for (const Polyline& l : a)
    for (const cv::Point2d& p : l.points) CHECK(p.x > 49 && p.x < 251 && p.y > 49 && p.y < 251);
}

TEST(Tone, TheReferenceGridOverInksLightTones) {
  // 4 levels at 1 mm pitch with a 0.5 mm pen: one layer already covers half the paper.
  const Polylines lines = grid_hatching(flat(0.3), kMPerPx, 0.001, 4);
  CHECK(!lines.empty());
  DOUBLES_EQUAL(0.5, drawn_darkness(lines, {300, 300}), 0.06);
  for (const Polyline& l : lines) {
    LONGS_EQUAL(2, static_cast<long>(l.points.size()));
    DOUBLES_EQUAL(l.points[0].y, l.points[1].y, 1e-9);  // 0°: the only layer at 0.3
  }
}

TEST(Tone, TheMeasuresAreOneForTheSameTonesAndMinusOneForTheInverse) {
  cv::Mat a(100, 120, CV_32FC1);
  cv::randu(a, 0.0, 1.0);
  cv::GaussianBlur(a, a, {0, 0}, 2);
  const cv::Rect all(0, 0, a.cols, a.rows);
  const ToneScore same = compare_tones(a, a, all);
  DOUBLES_EQUAL(1.0, same.ssim, 1e-6);
  DOUBLES_EQUAL(1.0, same.corr, 1e-6);
  const cv::Mat inv = 1.0 - a;
  const ToneScore opposite = compare_tones(a, inv, all);
  DOUBLES_EQUAL(-1.0, opposite.corr, 1e-6);
  CHECK(opposite.ssim < 0);
}

TEST(Tone, SalientLinesFindADarkCurveOnceAlongItsMiddle) {
  cv::Mat img(300, 300, CV_8UC1, cv::Scalar(230));
  cv::ellipse(img, {150, 150}, {90, 60}, 0, 0, 360, cv::Scalar(60), 3, cv::LINE_AA);
  const cv::Mat flow = tangent_flow(img, 0.003 / kMPerPx);
  const Polylines lines = salient_lines(img, kMPerPx, {}, {}, flow);
  CHECK(!lines.empty());
  double len = 0;
  for (const Polyline& l : lines) {
    len += l.length();
    for (const cv::Point2d& p : l.points) {
      const double u = (p.x - 150.5) / 90, v = (p.y - 150.5) / 60;
      CHECK(std::abs(std::hypot(u, v) - 1) < 0.05);  // on the curve, not beside it
    }
  }
  // Ramanujan's perimeter: the curve once, not its two sides.
  const double perimeter = M_PI * (3 * (90 + 60) - std::sqrt((3 * 90 + 60) * (90 + 3 * 60)));
  CHECK(len > 0.9 * perimeter && len < 1.1 * perimeter);
}

TEST_GROUP(Faces){};

TEST(Faces, TheBundledPortraitsShowOneFaceAndTheHouseNone) {
  for (const char* name : {"astronaut.jpg", "hopper.jpg", "house.png"}) {
    auto img = load_grayscale(sketchbot::test::source(std::string("examples/images/") + name), 300);
    CHECK_TRUE(static_cast<bool>(img));
    auto found = detect_faces(img->gray);
    CHECK_TRUE_TEXT(static_cast<bool>(found), found ? "" : found.error().c_str());
    const std::size_t want = std::string(name) == "house.png" ? 0 : 1;
    LONGS_EQUAL(static_cast<long>(want), static_cast<long>(found->faces.size()));
  }
  // Eileen Collins's face: the box holds the middle of the face (eyes to mouth, by hand at
  // 300 px: about (131, 75)).
  auto img = load_grayscale(sketchbot::test::source("examples/images/astronaut.jpg"), 300);
  auto found = detect_faces(img->gray);
  CHECK(found->faces.front().box.contains({131, 75}));
}

TEST(Faces, LandmarksMarkTheEyesBrowsNoseMouthAndJawInTheirPlaces) {
  // Grace Hopper, seen from the front: her right eye (points 36-41) on the picture's left, the
  // brows above the eyes, the nose tip between the eyes and the mouth, the jaw below them all.
  auto img = load_grayscale(sketchbot::test::source("examples/images/hopper.jpg"));
  auto found = detect_faces(img->gray);
  CHECK_TRUE_TEXT(static_cast<bool>(found), found ? "" : found.error().c_str());
  LONGS_EQUAL(1, found->faces.size());
  const Face& f = found->faces.front();
  STRCMP_EQUAL("landmarks", f.kind.c_str());
  LONGS_EQUAL(68, f.landmarks.size());
  auto mean = [&](int a, int b) {
    cv::Point2f m(0, 0);
    for (int k = a; k <= b; ++k) m += f.landmarks[static_cast<std::size_t>(k)] / float(b - a + 1);
    return m;
  };
  const cv::Point2f right_eye = mean(36, 41), left_eye = mean(42, 47), brows = mean(17, 26);
  const cv::Point2f nose_tip = f.landmarks[30], mouth = mean(48, 59), chin = f.landmarks[8];
  CHECK(right_eye.x < left_eye.x);
  CHECK(brows.y < right_eye.y && brows.y < left_eye.y);
  CHECK(nose_tip.y > right_eye.y && nose_tip.y < mouth.y);
  CHECK(chin.y > mouth.y);
  // Her eyes are 55 px apart in the 341 x 400 photo (by hand: 56), inside the box.
  DOUBLES_EQUAL(55, f.eye_distance_px(), 5);
  CHECK(f.box.contains(right_eye) && f.box.contains(left_eye) && f.box.contains(mouth));
}

TEST(Faces, SmallFacesInAGroupAreEachFoundWithTheirLandmarks) {
  // A group of five: the bundled sitters' faces, shrunk until their eyes are 16 to 30 px
  // apart, side by side on a grey ground with noise (no real group photo is bundled). The
  // cascades, at their defaults, find fewer of them.
  auto hopper = load_grayscale(sketchbot::test::source("examples/images/hopper.jpg"));
  auto astronaut = load_grayscale(sketchbot::test::source("examples/images/astronaut.jpg"));
  const cv::Mat hop = hopper->gray(cv::Rect(70, 40, 220, 240));  // her head and collar
  const cv::Mat eil = astronaut->gray(cv::Rect(110, 20, 130, 150));
  cv::Mat group(260, 900, CV_8UC1);
  cv::randn(group, 128, 20);
  const double eye_hop = 56, eye_eil = 33;  // the sources' eye distances
  const std::pair<const cv::Mat*, double> faces[] = {{&hop, 16 / eye_hop},
                                                     {&eil, 20 / eye_eil},
                                                     {&hop, 24 / eye_hop},
                                                     {&eil, 30 / eye_eil},
                                                     {&hop, 30 / eye_hop}};
  int x = 20;
  for (const auto& [src, s] : faces) {
    cv::Mat small;
    cv::resize(*src, small, cv::Size(), s, s, cv::INTER_AREA);
    small.copyTo(group(cv::Rect(x, 40, small.cols, small.rows)));
    x += small.cols + 40;
  }
  auto found = detect_faces(group);
  CHECK_TRUE_TEXT(static_cast<bool>(found), found ? "" : found.error().c_str());
  LONGS_EQUAL(5, found->faces.size());
  for (const Face& f : found->faces) {
    CHECK(f.eye_distance_px() > 12 && f.eye_distance_px() < 36);
    LONGS_EQUAL(68, f.landmarks.size());
  }
  FaceOptions cascades;
  cascades.finder = FaceFinder::cascades;
  auto old = detect_faces(group, cascades);
  CHECK(old.ok());
  UT_PRINT(("group of 5: landmarks found " + std::to_string(found->faces.size()) +
            ", the cascades " + std::to_string(old->faces.size()))
               .c_str());
  CHECK(old->faces.size() < found->faces.size());
}

TEST(Faces, AMissingLandmarkModelNamesItsPackage) {
  FaceOptions o;
  o.landmark_model = "/nonexistent/shape_predictor_68_face_landmarks.dat";
  const cv::Mat gray(120, 160, CV_8UC1, cv::Scalar(128));
  auto found = detect_faces(gray, o);
  CHECK_FALSE(found.ok());
  STRCMP_CONTAINS("/nonexistent/shape_predictor_68_face_landmarks.dat", found.error().c_str());
  STRCMP_CONTAINS("libdlib-data", found.error().c_str());
  // Where it is looked for, when none is named: $SKETCHBOT_DLIB_MODELS, then /usr/share/dlib.
  auto model = find_landmark_model();
  if (!model) STRCMP_CONTAINS("libdlib-data", model.error().c_str());
}

TEST(Faces, MissingCascadesSayWhereTheyWereLookedForAndWhatToInstall) {
  // Only a folder without the cascade files: the search goes on to the system folders, so
  // this checks the message only when those are absent too.
  auto dir = find_cascades();
  if (dir) {
    CHECK(!dir->empty());
    return;
  }
  STRCMP_CONTAINS("opencv-data", dir.error().c_str());
}

TEST_GROUP(BoldInk){};

TEST(BoldInk, IconsInWideStrokesAreDrawnFilledNotAsHollowOutlines) {
  // Icons in 6 px strokes and a filled square, black on white, 300 px over 120 mm: the
  // strokes are 2.4 mm wide, a 0.5 mm pen's line along their middle would leave them hollow.
  cv::Mat img(200, 300, CV_8UC1, cv::Scalar(255));
  cv::circle(img, {60, 70}, 35, cv::Scalar(0), 6, cv::LINE_AA);
  cv::line(img, {130, 30}, {130, 120}, cv::Scalar(0), 6, cv::LINE_AA);
  cv::line(img, {130, 120}, {180, 120}, cv::Scalar(0), 6, cv::LINE_AA);
  cv::rectangle(img, {210, 40}, {270, 100}, cv::Scalar(0), cv::FILLED);
  PrepareOptions o;
  o.region = {0, 0.12, 0, 0.08};
  auto p = prepare(img, o);
  CHECK_TRUE(static_cast<bool>(p));
  CHECK_TRUE(p->mode == TraceMode::ink);
  CHECK_TRUE(p->filled);
  STRCMP_CONTAINS("bold line art", p->mode_reason.c_str());
  // The pen's cover on the ink: the ink is drawn solid, the paper stays white.
  const cv::Mat cover = render_cover(p->strokes, p->map, img.size(), 0.0005, 8);
  cv::Mat ink = img < 128, small;
  cv::resize(cover, small, img.size(), 0, 0, cv::INTER_AREA);
  const double on_ink = cv::mean(small, ink)[0];
  cv::Mat paper_far;
  cv::erode(img > 128, paper_far, cv::Mat(), {-1, -1}, 4);
  const double on_paper = cv::mean(small, paper_far)[0];
  CHECK_TEXT(on_ink > 0.85, std::to_string(on_ink).c_str());
  CHECK_TEXT(on_paper < 0.02, std::to_string(on_paper).c_str());
  // Without the fill (--fill off) the same ink is drawn by its centreline alone: hollow.
  o.fill_ink = 0;
  auto q = prepare(img, o);
  cv::resize(render_cover(q->strokes, q->map, img.size(), 0.0005, 8), small, img.size(), 0, 0,
             cv::INTER_AREA);
  CHECK(cv::mean(small, ink)[0] < 0.5);
}

TEST(BoldInk, LineArtAndSilhouettesKeepTheirModes) {
  for (const char* name : {"house.png", "text.png", "horse.png"}) {
    auto img = load_grayscale(sketchbot::test::source(std::string("examples/images/") + name), 300);
    auto p = prepare(img->gray, {});
    CHECK_FALSE(p->filled);
    CHECK_TRUE(p->mode ==
               (std::string(name) == "horse.png" ? TraceMode::centerline : TraceMode::ink));
  }
}
