// Image → table map (paper eq. 7–8).
#include <CppUTest/TestHarness.h>

#include "sketchbot/kinematics/image_map.hpp"

using namespace sketchbot::kinematics;

namespace {
const TableRegion kPaperRegion{0.0, 0.15, 0.0, 0.10};  // 15 x 10 cm
ImageToTable make(const ImageBox& b, FitMode mode, VToTableY dir = VToTableY::decreasing) {
  auto m = ImageToTable::make(b, kPaperRegion, mode, dir);
  if (!m) FAIL(m.error().c_str());
  return *m;
}
void near(double x, double y, const Eigen::Vector2d& p) {
  DOUBLES_EQUAL(x, p.x(), 1e-12);
  DOUBLES_EQUAL(y, p.y(), 1e-12);
}
}  // namespace

TEST_GROUP(ImageMap){};

TEST(ImageMap, FitKeepsTheAspectRatioAndCentres) {
  // The paper's 300 x 300 px onto 15 x 10 cm: a 10 x 10 cm square in the middle.
  const auto m = make({0, 300, 0, 300}, FitMode::fit);
  DOUBLES_EQUAL(m.scale_x(), m.scale_y(), 0);
  near(0.025, 0.10, m.apply(0, 0));      // top-left of the image: left, far edge
  near(0.125, 0.00, m.apply(300, 300));  // bottom-right: right, near edge
  near(0.075, 0.05, m.apply(150, 150));
}

TEST(ImageMap, StretchFillsTheRegionAsThePaperPrintsIt) {
  const auto m = make({0, 300, 0, 300}, FitMode::stretch);
  near(0.0, 0.10, m.apply(0, 0));
  near(0.15, 0.0, m.apply(300, 300));
  DOUBLES_EQUAL(0.15 / 300, m.scale_x(), 1e-15);
  DOUBLES_EQUAL(0.10 / 300, m.scale_y(), 1e-15);
}

TEST(ImageMap, BoxOffsetIsRemoved) {
  const auto m = make({50, 250, 100, 200}, FitMode::stretch);
  near(0.0, 0.10, m.apply(50, 100));
  near(0.15, 0.0, m.apply(250, 200));
}

TEST(ImageMap, TableYCanGrowDownThePicture) {
  const auto m = make({0, 300, 0, 300}, FitMode::fit, VToTableY::increasing);
  near(0.025, 0.0, m.apply(0, 0));
  near(0.125, 0.10, m.apply(300, 300));
}

TEST(ImageMap, WideImageFitsTheWidth) {
  const auto m = make({0, 600, 0, 100}, FitMode::fit);  // 6:1
  near(0.0, 0.0625, m.apply(0, 0));
  near(0.15, 0.0375, m.apply(600, 100));
}

TEST(ImageMap, ALineWithNoHeightStillFits) {
  const auto m = make({0, 100, 5, 5}, FitMode::fit);
  near(0.0, 0.05, m.apply(0, 5));
  near(0.15, 0.05, m.apply(100, 5));
}

TEST(ImageMap, Errors) {
  auto m = ImageToTable::make({0, 10, 0, 10}, {0, 0, 0, 1}, FitMode::fit, VToTableY::decreasing);
  CHECK_FALSE(m);
  STRCMP_EQUAL("the table region has zero size", m.error().c_str());
  m = ImageToTable::make({3, 3, 4, 4}, kPaperRegion, FitMode::fit, VToTableY::decreasing);
  CHECK_FALSE(m);
  STRCMP_EQUAL("the image box has no extent to map", m.error().c_str());
  CHECK_FALSE(
      ImageToTable::make({0, 10, 4, 4}, kPaperRegion, FitMode::stretch, VToTableY::decreasing));
  m = ImageToTable::make({0, NAN, 0, 1}, kPaperRegion, FitMode::fit, VToTableY::decreasing);
  CHECK_FALSE(m);
  STRCMP_EQUAL("non-finite image box or region", m.error().c_str());
}
