// The plan job (vision/plan_job.hpp) as a function: a request becomes a result with its plan,
// its reports and its files; bad requests are refused before any work.
#include "sketchbot/vision/plan_job.hpp"

#include <CppUTest/TestHarness.h>

#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::vision;

namespace {
PlanRequest request(const char* example) {
  PlanRequest r;
  r.image = test::source(std::string("examples/") + example);
  CHECK_TRUE(settle_request(r));
  return r;
}
}  // namespace

TEST_GROUP(PlanJob){};

TEST(PlanJob, LineArtBecomesAPlanWithItsReportsAndFiles) {
  const PlanRequest r = request("images/house.png");
  auto res = run_plan_job(r);
  STRCMP_EQUAL("", res.error().c_str());
  CHECK_TRUE(res->main.prep.mode == TraceMode::ink);
  CHECK_FALSE(res->main.plan.strokes.empty());
  CHECK_TRUE(res->main.time.total_s > 0);
  CHECK_FALSE(res->paper.has_value());  // no --compare
  STRCMP_CONTAINS("# prepared by sketch-plan from house.png (ink, order two-opt)\n",
                  plan_file_text(*res).c_str());
  const std::string json = plan_report_json(r, *res);
  STRCMP_CONTAINS("\"mode_chosen\": \"ink\"", json.c_str());
  STRCMP_CONTAINS("\"config\": null", json.c_str());
  STRCMP_CONTAINS("  pen lifts   ", plan_report_text(r, *res).c_str());
  auto files = plan_output_files(r, *res, {"p.yaml", "", "p.json", ""});
  CHECK_TRUE(files);
  LONGS_EQUAL(2, files->size());
  STRCMP_EQUAL("p.json", (*files)[1].first.c_str());
  STRCMP_EQUAL(json.c_str(), (*files)[1].second.c_str());
}

TEST(PlanJob, ComparesWithThePapersMethodAndFitsATimeBudget) {
  PlanRequest r = request("images/astronaut.jpg");
  r.compare = true;
  r.time_budget_s = 120;
  auto res = run_plan_job(r);
  STRCMP_EQUAL("", res.error().c_str());
  CHECK_TRUE(res->main.prep.mode == TraceMode::portrait);
  CHECK_TRUE(res->fit.fitted);
  CHECK_TRUE(res->main.time.total_s <= 120);
  CHECK_TRUE(res->fit.full_s > 120);
  CHECK_TRUE(res->paper && res->edges && res->grid);
  CHECK_TRUE(res->main.tone.has_value());
  STRCMP_CONTAINS("\"paper_method\"", plan_report_json(r, *res).c_str());
}

TEST(PlanJob, BadRequestsAreRefusedWithOneLine) {
  PlanRequest r;
  r.hatch_pitch_mm = 0.3;  // under a 0.5 mm pen
  STRCMP_CONTAINS("--hatch-pitch-mm 0.3 with --pen-width-mm 0.5",
                  settle_request(r).error().c_str());
  r = PlanRequest{};
  r.compare = true;
  STRCMP_CONTAINS("--compare", check_request(r, true, false).error().c_str());
  STRCMP_CONTAINS("--preview", check_request(PlanRequest{}, true, true).error().c_str());
  r = PlanRequest{};
  r.layers = {"a"};
  STRCMP_CONTAINS("--layers", check_request(r, false, false).error().c_str());
  CHECK_TRUE(check_request(r, true, false));
  STRCMP_EQUAL("two outputs go to the same file x",
               check(PlanOutputs{"x", "", "x", ""}).error().c_str());
  r = request("images/house.png");
  r.image += ".missing.png";
  STRCMP_CONTAINS("cannot open", run_plan_job(r).error().c_str());
  CHECK_TRUE(is_svg_file(test::source("examples/drawings/flower.svg")));
  CHECK_FALSE(is_svg_file(test::source("examples/images/house.png")));
}

TEST(PlanJob, TheBudgetFitsLineModesTooByDroppingTheShortestStrokes) {
  // The cat's edges take 154 s on the default region's limits; within 120 s the shortest go.
  PlanRequest r = request("images/chelsea.jpg");
  r.prep.mode = TraceMode::centerline;
  r.time_budget_s = 0;
  auto whole = run_plan_job(r);
  CHECK_TEXT(whole.ok(), whole ? "" : whole.error().c_str());
  const double whole_s = whole->main.time.total_s;
  r.time_budget_s = 0.8 * whole_s;
  auto fitted = run_plan_job(r);
  CHECK_TEXT(fitted.ok(), fitted ? "" : fitted.error().c_str());
  CHECK(fitted->fit.fitted);
  CHECK(fitted->main.time.total_s <= r.time_budget_s);
  CHECK(fitted->main.time.total_s >= 0.85 * r.time_budget_s);  // filled, not starved
  CHECK(fitted->fit.lines_min_mm > 0);
  // Every stroke left is at least that long (on the paper, within the clean-up's rounding).
  STRCMP_CONTAINS("the strokes shorter than", fitted->fit.dropped.c_str());
  // A budget even the longest stroke alone is over says so.
  r.time_budget_s = 1;
  auto none = run_plan_job(r);
  CHECK_FALSE(none.ok());
  STRCMP_CONTAINS("no plan fits --time-budget 1 s", none.error().c_str());
}

TEST(PlanJob, TheBoothsTwoMinutesKeepTheFeaturesAndTheFaceStillReads) {
  // --time-budget 120: the features are drawn first and kept whole; the tone is thinned.
  PlanRequest r = request("images/astronaut.jpg");
  r.time_budget_s = 120;
  auto res = run_plan_job(r);
  CHECK_TEXT(res.ok(), res ? "" : res.error().c_str());
  CHECK(res->main.time.total_s <= 120);
  CHECK(res->main.prep.features.lines >= 9);
  CHECK(res->main.faces_read && res->main.faces_read->read == 1);
}

TEST(PlanJob, ABudgetTooShortForEveryFeatureDrawsLessOfEachFaceAndKeepsThemAll) {
  // A large group in the booth: the features alone are over the budget. Here one face and
  // shorter budgets: the fit draws less of each face (six lines, then four) before it gives
  // up, and every face stays. (Six lines from the landmarks, and the hairline traced.)
  PlanRequest r = request("images/astronaut.jpg");
  std::optional<PlanResult> reduced;
  for (double b : {30.0, 24.0, 20.0, 16.0, 13.0, 11.0, 9.0, 7.0}) {
    r.time_budget_s = b;
    auto res = run_plan_job(r);
    if (!res) continue;
    CHECK(res->main.time.total_s <= b);
    if (res->fit.features == FeatureDetail::full) {
      CHECK(res->main.prep.features.lines >= 9);
      continue;
    }
    reduced = std::move(*res);
    break;
  }
  CHECK_TEXT(reduced.has_value(), "no budget made the fit reduce the features");
  LONGS_EQUAL(1, reduced->main.prep.features.faces);
  const FeatureStats& st = reduced->main.prep.features;
  CHECK(st.lines - st.hair_lines <= 6);
  CHECK(st.lines - st.hair_lines >= 4);
  CHECK(st.hair_lines == 0 || st.hair == 1);  // the hairline, where the fit kept it
  STRCMP_CONTAINS("of the faces all but their jaws", reduced->fit.dropped.c_str());
  STRCMP_CONTAINS("\"features\": \"", plan_report_json(r, *reduced).c_str());
  r.time_budget_s = 1;
  auto none = run_plan_job(r);
  CHECK_FALSE(none.ok());
  STRCMP_CONTAINS("the least of the faces' features alone is over it", none.error().c_str());
}
