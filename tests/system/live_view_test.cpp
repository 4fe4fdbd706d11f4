// sketchd --view in a real browser: Debian's chromium, headless, opens the page while sketchd
// draws on the loopback arm (real clock); two screenshots some seconds apart show the strokes
// appearing, and the page's DOM the progress text.
#include <CppUTest/TestHarness.h>

#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "support/four_strokes.hpp"
#include "support/process.hpp"

using namespace sketchbot::test;

namespace {

const char* kChromium = "/usr/bin/chromium";

// One headless chromium run on the page: a screenshot, or the DOM after its scripts ran.
ProcessResult chromium(const std::string& profile, const std::string& url,
                       const std::string& screenshot) {
  std::vector<std::string> args = {"--headless",
                                   "--no-sandbox",  // CI runs as root
                                   "--disable-gpu",
                                   "--hide-scrollbars",
                                   "--window-size=1000,760",
                                   "--user-data-dir=" + profile,
                                   "--virtual-time-budget=1500"};
  args.push_back(screenshot.empty() ? "--dump-dom" : "--screenshot=" + screenshot);
  args.push_back(url);
  return run_process(kChromium, args);
}

// Pixels of the pen's ink (near black) in a screenshot.
int ink_pixels(const std::string& png) {
  const cv::Mat m = cv::imread(png, cv::IMREAD_GRAYSCALE);
  if (m.empty()) return -1;
  cv::Mat dark;
  cv::threshold(m, dark, 80, 255, cv::THRESH_BINARY_INV);
  // Below the title line: the paper only.
  return cv::countNonZero(dark(cv::Rect(0, 60, dark.cols, dark.rows - 60)));
}

}  // namespace

TEST_GROUP(LiveViewBrowser){};

TEST(LiveViewBrowser, TheStrokesAppearOnThePageWhileSketchdDraws) {
  CHECK_TEXT(access(kChromium, X_OK) == 0,
             "chromium is not installed: ./toolchain/install-deps.sh test installs it");
  const std::string dir = temp_dir("view");
  std::ofstream(dir + "/plan.yaml") << kFourStrokesPlan;
  const std::string out = dir + "/sketchd.out";
  // The loop as a robot's (SCHED_FIFO 50 where the test is root); the page's server thread
  // runs at normal priority beside it.
  Background run(bin("sketchd"),
                 {"--config", realtime_setup(source("config/loopback.yaml"), dir), "--plan",
                  dir + "/plan.yaml", "--clock", "real", "--view", "0"},
                 out);
  CHECK(run.started());
  // The port it printed.
  std::string url;
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (url.empty() && std::chrono::steady_clock::now() < end) {
    const std::string said = read_file(out);
    const std::size_t at = said.find("live view on ");
    if (at != std::string::npos && said.find('\n', at) != std::string::npos)
      url = said.substr(at + 13, said.find('\n', at) - at - 13);
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  CHECK_TEXT(url.rfind("http://127.0.0.1:", 0) == 0, read_file(out).c_str());
  // Early in the first stroke, then some seconds later (the drawing takes ~15 s).
  std::this_thread::sleep_for(std::chrono::milliseconds(2000));
  const ProcessResult a = chromium(dir + "/profile", url, dir + "/early.png");
  const ProcessResult dom = chromium(dir + "/profile", url, "");
  std::this_thread::sleep_for(std::chrono::milliseconds(5000));
  const ProcessResult b = chromium(dir + "/profile", url, dir + "/later.png");
  LONGS_EQUAL(0, run.wait());
  LONGS_EQUAL_TEXT(0, a.exit_code, a.err.c_str());
  LONGS_EQUAL_TEXT(0, b.exit_code, b.err.c_str());
  // The page as the browser built it: the progress line, the plan's four strokes.
  STRCMP_CONTAINS(" of 4 \u00b7 ", dom.out.c_str());
  STRCMP_CONTAINS("s left", dom.out.c_str());
  std::size_t plans = 0;
  for (std::size_t at = dom.out.find("class=\"plan\""); at != std::string::npos;
       at = dom.out.find("class=\"plan\"", at + 1))
    ++plans;
  LONGS_EQUAL(4, plans);
  const int early = ink_pixels(dir + "/early.png"), later = ink_pixels(dir + "/later.png");
  UT_PRINT(("live view: ink pixels on the page " + std::to_string(early) + " at 2 s, " +
            std::to_string(later) + " some 6 s later")
               .c_str());
  CHECK(early > 50);
  CHECK(later > 2 * early);
  std::filesystem::remove_all(dir);
}
