// The main job end to end: a picture the test draws → sketch-draw (sketch-plan, sketchd on the
// loopback NAO arm, sketch-render) → the report's figures against bounds; and sketch-render's
// bad inputs.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "support/json.hpp"
#include "support/process.hpp"
#include "support/stats.hpp"

using namespace sketchbot;
using namespace sketchbot::test;
namespace fs = std::filesystem;

TEST_GROUP(SketchDraw) {
  std::string dir;
  void setup() override {
    dir = temp_dir("sketchdraw");
  }
  void teardown() override {
    fs::remove_all(dir);
  }
};

TEST(SketchDraw, APictureIsPreparedDrawnAndReportedWithinBounds) {
  // A small picture: a square and a circle (two closed outlines).
  cv::Mat img(120, 180, CV_8UC1, cv::Scalar(255));
  cv::rectangle(img, {20, 25}, {80, 95}, cv::Scalar(0), cv::FILLED);
  cv::circle(img, {130, 60}, 30, cv::Scalar(40), cv::FILLED, cv::LINE_AA);
  const std::string png = dir + "/shapes.png";
  CHECK_TRUE(cv::imwrite(png, img));
  const std::string out = dir + "/out";
  // The script runs this build's programs (sanitizer builds test their own).
  const std::string bin_dir = fs::path(bin("sketchd")).parent_path().string();
  const auto r = run_process(
      "/usr/bin/env", {"SKETCHBOT_BIN=" + bin_dir, source("tools/sketch-draw.sh"), png, "-o", out,
                       "--", "--mode", "centerline"});  // outlines (automatic mode fills them)
  if (r.exit_code != 0) FAIL((r.out + r.err).c_str());
  for (const char* f :
       {"plan.yaml", "plan.svg", "plan-stats.json", "preview.png", "log.csv", "sketchd-stats.json",
        "overlay.svg", "overlay.png", "report.txt", "report.json"})
    CHECK_TRUE(fs::file_size(fs::path(out) / f) > 0);
  const cv::Mat overlay = cv::imread(out + "/overlay.png");
  CHECK_FALSE(overlay.empty());
  CHECK_FALSE(cv::imread(out + "/preview.png").empty());

  const std::string rep = read_file(out + "/report.json");
  const std::string plan_stats = read_file(out + "/plan-stats.json");
  STRCMP_EQUAL("true", json_text(rep, "complete").c_str());
  STRCMP_EQUAL("done", json_text(rep, "reason").c_str());
  STRCMP_CONTAINS("loopback.yaml", json_text(rep, "config").c_str());
  // Two outlines, one lift between them.
  DOUBLES_EQUAL(2, json_number(rep, "strokes"), 0);
  DOUBLES_EQUAL(1, json_number(rep, "pen_lifts"), 0);
  // Per-axis error in the table frame: well under a millimetre squared in the plane, and the
  // variance never above the MSE.
  for (int k = 0; k < 3; ++k) {
    const double mse = json_item(rep, "error_mm2.mse", k),
                 var = json_item(rep, "error_mm2.variance", k);
    CHECK_TRUE(mse >= 0 && mse < 0.5);
    CHECK_TRUE(var <= mse + 1e-9);
  }
  CHECK_TRUE(json_number(rep, "error_mm.rms_xy") < 0.6);
  CHECK_TRUE(json_number(rep, "error_mm.max_xy") < 2.0);
  CHECK_TRUE(json_number(rep, "deviation_mm.rms") < 0.6);
  // Times: the draw phase matches the planned path to a cycle or two; the estimate of
  // sketch-plan is that same path.
  const double draw = json_number(rep, "time_s.draw");
  const double planned = json_number(rep, "time_s.planned_path");
  DOUBLES_EQUAL(planned, draw, 0.03);
  DOUBLES_EQUAL(json_number(plan_stats, "estimate_s.total"), planned, 0.01);
  // Lengths: executed pen-down within 5 % of the plan's (the simulated encoders quantise the
  // measured path to about 0.2 mm, which adds length even resampled every millimetre).
  const double pd = json_number(rep, "length_mm.planned_down"),
               ed = json_number(rep, "length_mm.executed_down");
  DOUBLES_EQUAL(pd, ed, 0.05 * pd);
  DOUBLES_EQUAL(json_number(plan_stats, "pen_down_mm"), pd, 0.01);
  // The loop timing came along.
  CHECK_TRUE(json_number(rep, "loop.cycles") > 100);
  // The motion rules, as executed (docs/sketchd.md "Timed path"): the reference keeps to the
  // corner tolerance (0.05 mm, plus the log's 1 µm rounding), the one hop between the outlines
  // (far apart) keeps the 10 mm lift outside its take-off and landing zones.
  DOUBLES_EQUAL(1, json_number(rep, "motion.hops"), 0);
  CHECK_TRUE(json_number(rep, "motion.reference_off_plan_max_mm") <= 0.0515);
  CHECK_TRUE(json_number(rep, "motion.lowest_full_hop_mm") >= 10.0 - 1e-3);
  CHECK_TRUE(json_number(rep, "motion.lowest_full_hop_mm") <= 13.0);
}

TEST(SketchDraw, TheBundledHouseDrawsOnTheCia402Arm) {
  // The main job with config/cia402-loopback.yaml: the CAN arm of CiA 402 drives in CSP.
  const std::string out = dir + "/house";
  const std::string bin_dir = fs::path(bin("sketchd")).parent_path().string();
  const auto r =
      run_process("/usr/bin/env", {"SKETCHBOT_BIN=" + bin_dir, source("tools/sketch-draw.sh"),
                                   source("examples/images/house.png"), "-o", out, "--config",
                                   source("config/cia402-loopback.yaml")});
  if (r.exit_code != 0) FAIL((r.out + r.err).c_str());
  const std::string rep = read_file(out + "/report.json");
  STRCMP_EQUAL("true", json_text(rep, "complete").c_str());
  STRCMP_CONTAINS("cia402-loopback.yaml", json_text(rep, "config").c_str());
  CHECK_TRUE(json_number(rep, "error_mm.rms_xy") < 0.4);
  const rt::RunStats stats = test::sketchd_stats(out + "/sketchd-stats.json");
  for (const char* j : {"base_yaw", "shoulder", "elbow"}) {
    DOUBLES_EQUAL(0, test::counter(stats, std::string(j) + ".missed"), 0);
    DOUBLES_EQUAL(0, test::counter(stats, std::string("sim.") + j + ".enabled"), 0);
  }
}

TEST(SketchDraw, RenderRefusesBadInputAndWritesNothing) {
  const std::string out = dir + "/r";
  fs::create_directory(out);
  const std::string plan = source("examples/plans/house.yaml");
  // A real log to corrupt: sketchd on the hand-drawn plan, cut short.
  const std::string log = dir + "/log.csv";
  auto s = run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan", plan,
                                        "--log", log, "--cycles", "1500"});
  LONGS_EQUAL(0, s.exit_code);
  const std::string text = read_file(log);
  const std::string header = text.substr(0, text.find('\n') + 1);
  std::string body = text.substr(header.size());
  const std::string bad_number = dir + "/bad_number.csv";
  {
    std::string row = body.substr(0, body.find('\n'));
    const std::string b = header + "0.0x" + row.substr(row.find(',')) + "\n";  // t_s broken
    std::ofstream(bad_number) << b;
  }
  const std::string short_row = dir + "/short.csv";
  std::ofstream(short_row) << header << "0.0,draw,0\n";
  const std::string no_cols = dir + "/nocols.csv";
  std::ofstream(no_cols) << "a,b,c\n1,2,3\n";
  const std::string other_plan = dir + "/tiny.yaml";
  std::ofstream(other_plan) << "version: 1\nunits: m\nframe: table\nstrokes:\n"
                               "  - points: [[0.02, 0.02], [0.03, 0.02]]\n";
  struct Case {
    std::vector<std::string> args;
    const char* says;
  };
  const std::vector<Case> cases = {
      {{"--plan", plan, "--log", dir + "/none.csv", "-o", out}, "cannot open"},
      {{"--plan", plan, "--log", bad_number, "-o", out}, "bad_number.csv:2:1: t_s"},
      {{"--plan", plan, "--log", short_row, "-o", out}, "short.csv:2:1: expected"},
      {{"--plan", plan, "--log", no_cols, "-o", out}, "not a sketchd log"},
      {{"--plan", other_plan, "--log", log, "-o", out}, "not this plan's log"},
      {{"--plan", plan, "--log", log, "-o", dir + "/nowhere"}, "not a folder"},
      {{"--plan", plan, "--log", log, "-o", out, "--stats", no_cols}, "not sketchd's --stats"},
      {{"--plan", plan, "--log", log}, "required"},
  };
  for (const Case& c : cases) {
    const auto r = run_process(bin("sketch-render"), c.args);
    if (r.exit_code == 0 || r.err.find(c.says) == std::string::npos)
      FAIL(("expected '" + std::string(c.says) + "', got " + std::to_string(r.exit_code) + ": " +
            r.err)
               .c_str());
    CHECK_TRUE(fs::is_empty(out));
  }
  // The log cut short renders, and says it is incomplete.
  const auto ok = run_process(bin("sketch-render"), {"--plan", plan, "--log", log, "-o", out});
  LONGS_EQUAL(0, ok.exit_code);
  STRCMP_CONTAINS("INCOMPLETE", ok.out.c_str());
}

TEST(SketchDraw, RenderFlagsALogWithGaps) {
  // A complete run's log with five rows taken out of the middle (what a full ring on the real
  // clock leaves): the report says where the log has gaps; the untouched log has none.
  const std::string plan = source("examples/plans/house.yaml");
  const std::string log = dir + "/log.csv", stats = dir + "/s.json";
  auto s = run_process(bin("sketchd"), {"--config", source("config/loopback.yaml"), "--plan", plan,
                                        "--log", log, "--stats", stats});
  LONGS_EQUAL(0, s.exit_code);
  LONGS_EQUAL(0, test::sketchd_stats(stats).log_dropped);
  const std::string whole = dir + "/whole", holed = dir + "/holed";
  fs::create_directory(whole);
  fs::create_directory(holed);
  auto r = run_process(bin("sketch-render"),
                       {"--plan", plan, "--log", log, "--stats", stats, "-o", whole});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("every cycle", read_file(whole + "/report.txt").c_str());
  STRCMP_CONTAINS("\"log_complete\": true, \"log_gaps\": 0",
                  read_file(whole + "/report.json").c_str());

  std::istringstream in(read_file(log));
  std::string line, cut;
  for (int i = 0; std::getline(in, line); ++i) {
    if (i >= 1000 && i < 1005) continue;  // rows 999..1003 of the data
    cut += line + "\n";
  }
  const std::string cut_log = dir + "/cut.csv";
  std::ofstream(cut_log) << cut;
  r = run_process(bin("sketch-render"),
                  {"--plan", plan, "--log", cut_log, "--stats", stats, "-o", holed});
  LONGS_EQUAL(0, r.exit_code);
  STRCMP_CONTAINS("GAPS: 1 gap(s), 5 cycle(s) missing", read_file(holed + "/report.txt").c_str());
  STRCMP_CONTAINS("\"log_complete\": false, \"log_gaps\": 1, \"log_missing_cycles\": 5",
                  read_file(holed + "/report.json").c_str());
  // The last rows missing show against the stats' cycle count.
  const std::string tail_log = dir + "/tail.csv";
  std::ofstream(tail_log) << read_file(log).substr(
      0, read_file(log).rfind('\n', read_file(log).size() - 2) + 1);
  fs::remove_all(holed);
  fs::create_directory(holed);
  r = run_process(bin("sketch-render"),
                  {"--plan", plan, "--log", tail_log, "--stats", stats, "-o", holed});
  STRCMP_CONTAINS("GAPS: 1 gap(s), 1 cycle(s) missing", read_file(holed + "/report.txt").c_str());
}
