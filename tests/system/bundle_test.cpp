// The robot bundle as a user installs it (docs/cross.md, "The robot bundle"):
// `cmake --install BUILD --prefix DIR --strip --component robot` gives the robot-side programs,
// stripped and (in the NAO presets) static as built, the set-up files and the example plans;
// the installed sketchd draws the bundled house on the installed loopback set-up (through the
// target's emulator in a cross build), and it is at most 8 MiB.
#include <CppUTest/TestHarness.h>

#include <filesystem>
#include <string>
#include <vector>

#include "support/process.hpp"

using namespace sketchbot::test;

TEST_GROUP(Bundle){};

TEST(Bundle, TheInstalledBundleDrawsTheHouseOnTheLoopbackArm) {
  const std::string dir = temp_dir("bundle");
  const std::string prefix = dir + "/sketchbot";
  const ProcessResult in = run_process(
      SKETCHBOT_CMAKE_COMMAND,
      {"--install", SKETCHBOT_BUILD_DIR, "--prefix", prefix, "--strip", "--component", "robot"});
  LONGS_EQUAL_TEXT(0, in.exit_code, (in.out + in.err).c_str());
  for (const char* p : {"sketchd", "sketch-calibrate", "sketch-jitter", "sketch-kin", "sketch-sim",
                        "sketch-lola-sim"})
    CHECK_TEXT(std::filesystem::exists(prefix + "/bin/" + p), p);
  for (const char* f : {"config/loopback.yaml", "config/nao-v6.yaml", "config/nao-v5.yaml",
                        "plans/house.yaml", "systemd/sketchd.service"})
    CHECK_TEXT(std::filesystem::exists(prefix + "/share/sketchbot/" + f), f);
  const auto size = std::filesystem::file_size(prefix + "/bin/sketchd");
  UT_PRINT(("installed sketchd: " + std::to_string(size) + " bytes (stripped)").c_str());
#ifdef SKETCHBOT_BUNDLE_SIZE_BOUND
  CHECK_TEXT(size <= 8u << 20, std::to_string(size).c_str());
#endif
  // The installed program, from the installed files only.
  std::vector<std::string> cmd = target_command(prefix + "/bin/sketchd");
  const std::string program = cmd.front();
  cmd.erase(cmd.begin());
  const std::vector<std::string> args = {
      "--config", prefix + "/share/sketchbot/config/loopback.yaml",
      "--plan",   prefix + "/share/sketchbot/plans/house.yaml",
      "--clock",  "virtual",
      "--log",    dir + "/run.csv",
      "--stats",  dir + "/run.json"};
  cmd.insert(cmd.end(), args.begin(), args.end());
  const ProcessResult run = run_process(program, cmd);
  LONGS_EQUAL_TEXT(0, run.exit_code, (run.out + run.err).c_str());
  STRCMP_CONTAINS("sketchd: done after", run.out.c_str());
  STRCMP_CONTAINS("\"reason\": \"done\"", read_file(dir + "/run.json").c_str());
  std::filesystem::remove_all(dir);
}
