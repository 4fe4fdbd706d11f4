// sketchd --view in a real browser: Debian's chromium, headless, opens the page while sketchd
// draws on the loopback arm (real clock); two screenshots some seconds apart show the strokes
// appearing, and the page's DOM the progress text.
#include <CppUTest/TestHarness.h>

#include <fcntl.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <thread>
#include <vector>

#include "support/process.hpp"

extern char** environ;

using namespace sketchbot::test;

namespace {

const char* kPlan =
    "version: 1\nunits: m\nframe: table\nregion_m: {x: [0.0, 0.12], y: [0.0, 0.08]}\n"
    "strokes:\n"
    "  - points: [[0.020, 0.015], [0.060, 0.015]]\n"
    "  - points: [[0.020, 0.030], [0.040, 0.030], [0.040, 0.050]]\n"
    "  - points: [[0.060, 0.030], [0.080, 0.050], [0.100, 0.030]]\n"
    "  - points: [[0.070, 0.060], [0.110, 0.060]]\n";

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
  std::ofstream(dir + "/plan.yaml") << kPlan;
  std::vector<std::string> args = target_command(bin("sketchd"));
  for (const std::string& a : {std::string("--config"), source("config/loopback.yaml"),
                               std::string("--plan"), dir + "/plan.yaml", std::string("--clock"),
                               std::string("real"), std::string("--view"), std::string("0")})
    args.push_back(a);
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(a.data());
  argv.push_back(nullptr);
  const std::string out = dir + "/sketchd.out";
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, "/dev/null", O_WRONLY, 0);
  pid_t pid = -1;
  CHECK(posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0);
  posix_spawn_file_actions_destroy(&fa);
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
  int st = 0;
  waitpid(pid, &st, 0);
  CHECK(WIFEXITED(st));
  LONGS_EQUAL(0, WEXITSTATUS(st));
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
