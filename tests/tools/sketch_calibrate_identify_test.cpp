// sketch-calibrate identify, run as a process against a loopback arm whose simulated
// actuators are not what the set-up's joint models say (inertia ×2, viscous and Coulomb
// friction ×3, the arm's weight ×1.5): the house drawn by sketchd with the set-up's guess,
// after `identify --write`, and with the true models, all on the virtual clock.
#include <CppUTest/TestHarness.h>

#include <chrono>
#include <cmath>
#include <csignal>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>

#include "support/json.hpp"
#include "support/process.hpp"

using namespace sketchbot::test;

namespace {

// The number after `key: ` in `line` (from `at`), its start and end; false when absent.
bool find_number(const std::string& line, const std::string& key, std::size_t& from,
                 std::size_t& to) {
  const std::size_t k = line.find(key + ": ");
  if (k == std::string::npos) return false;
  from = k + key.size() + 2;
  to = line.find_first_of(",}", from);
  return to != std::string::npos;
}

// Every `key: N` on the sim blocks' lines, scaled by `k`.
std::string scale_sim(const std::string& text, const std::string& key, double k) {
  std::string out;
  std::istringstream in(text);
  for (std::string l; std::getline(in, l);) {
    std::size_t from = 0, to = 0;
    if (l.rfind("    sim: {", 0) == 0 && find_number(l, key, from, to)) {
      std::ostringstream v;
      v << std::stod(l.substr(from, to - from)) * k;
      l = l.substr(0, from) + v.str() + l.substr(to);
    }
    out += l + "\n";
  }
  return out;
}

// The loopback set-up whose sim blocks differ from its models.
std::string mis_modelled() {
  std::string t = read_file(source("config/loopback.yaml"));
  t = scale_sim(t, "inertia_kg_m2", 2.0);
  t = scale_sim(t, "viscous_nm_s_rad", 3.0);
  t = scale_sim(t, "coulomb_nm", 3.0);
  t = scale_sim(t, "gravity_nm", 1.5);
  return t;
}

// The same with each joint's model the sim block's own numbers.
std::string true_models(const std::string& mis) {
  std::string out, sim;
  std::istringstream in(mis);
  for (std::string l; std::getline(in, l);) {
    if (l.rfind("    sim: {", 0) == 0) sim = l;
    if (l.rfind("    model: {", 0) == 0) {
      std::string m = "    model: {";
      for (const char* key :
           {"inertia_kg_m2", "viscous_nm_s_rad", "coulomb_nm", "gravity_nm", "gravity_zero_rad"}) {
        std::size_t from = 0, to = 0;
        if (!find_number(sim, key, from, to)) continue;
        m += (m.back() == '{' ? "" : ", ") + std::string(key) + ": " + sim.substr(from, to - from);
      }
      l = m + "}";
    }
    out += l + "\n";
  }
  return out;
}

double house_rms(const std::string& dir, const std::string& text, const std::string& name) {
  const std::string cfg = dir + "/" + name + ".yaml", stats = dir + "/" + name + ".json";
  std::ofstream(cfg) << text;
  const ProcessResult r =
      run_process(bin("sketchd"), {"--config", cfg, "--plan", source("examples/plans/house.yaml"),
                                   "--clock", "virtual", "--stats", stats});
  if (r.exit_code != 0) FAIL(("sketchd " + name + ": " + r.err).c_str());
  return json_number(read_file(stats), "tracking_rms_mm");
}

}  // namespace

TEST_GROUP(SketchCalibrateIdentify){};

TEST(SketchCalibrateIdentify, TheIdentifiedModelsTrackWithinAFifthOfTheTrueOnes) {
  const std::string dir = temp_dir("identify");
  const std::string mis = mis_modelled();
  const double guess = house_rms(dir, mis, "guess");
  const double truth = house_rms(dir, true_models(mis), "truth");
  const std::string cfg = dir + "/identified.yaml";
  std::ofstream(cfg) << mis;
  const ProcessResult r = run_process(
      bin("sketch-calibrate"), {"identify", "--config", cfg, "--clock", "virtual", "--write"});
  if (r.exit_code != 0) FAIL(("identify: " + r.out + r.err).c_str());
  const std::string written = read_file(cfg);
  // Every driven joint's model and the lead are measured; the held ones are left.
  size_t measured = 0;
  for (size_t p = written.find("# MEASURED"); p != std::string::npos;
       p = written.find("# MEASURED", p + 1))
    ++measured;
  LONGS_EQUAL(3, measured);
  CHECK(written.find("the lead MEASURED") != std::string::npos);
  const double identified = house_rms(dir, written, "after");
  UT_PRINT(("house RMS: the set-up's guess " + std::to_string(guess) + " mm, identified " +
            std::to_string(identified) + " mm, the true models " + std::to_string(truth) + " mm")
               .c_str());
  CHECK(identified <= 1.2 * truth);
  CHECK(identified < 0.8 * guess);
}

TEST(SketchCalibrateIdentify, WithoutWriteTheSetUpIsNotTouchedAndBadArgumentsAreUsageErrors) {
  const std::string dir = temp_dir("identify-dry");
  const std::string cfg = dir + "/c.yaml";
  const std::string text = read_file(source("config/loopback.yaml"));
  std::ofstream(cfg) << text;
  const ProcessResult r =
      run_process(bin("sketch-calibrate"), {"identify", "--config", cfg, "--clock", "virtual"});
  LONGS_EQUAL(0, r.exit_code);
  CHECK(r.out.find("RShoulderPitch: J ") != std::string::npos);
  CHECK(r.out.find("lead ") != std::string::npos);
  CHECK(r.out.find("the fastest within 0.30 mm RMS") != std::string::npos);
  STRCMP_EQUAL(text.c_str(), read_file(cfg).c_str());
  LONGS_EQUAL(2, run_process(bin("sketch-calibrate"), {"identify"}).exit_code);
  LONGS_EQUAL(
      2, run_process(bin("sketch-calibrate"), {"identify", "--config", cfg, "--amplitude", "2"})
             .exit_code);
  // The pen would have to come within the paper: refused before anything moves too far.
  const ProcessResult low =
      run_process(bin("sketch-calibrate"), {"identify", "--config", cfg, "--clock", "virtual",
                                            "--height", "0.005", "--min-height", "0.01"});
  LONGS_EQUAL(1, low.exit_code);
  CHECK(low.err.find("nothing written") != std::string::npos);
}

TEST(SketchCalibrateIdentify, ASignalTakesTheArmBackAndWritesNothing) {
  // On the real clock, SIGTERM in the first chirp: exit 3, the arm taken back where it
  // started, the set-up untouched.
  const std::string dir = temp_dir("identify-signal");
  const std::string cfg = dir + "/c.yaml", out = dir + "/out", err = dir + "/err";
  const std::string text = read_file(source("config/loopback.yaml"));
  std::ofstream(cfg) << text;
  Background p(bin("sketch-calibrate"), {"identify", "--config", cfg, "--write", "--clock", "real"},
               out, err);
  CHECK(p.started());
  const auto end = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (read_file(out).find("a chirp of") == std::string::npos &&
         std::chrono::steady_clock::now() < end)
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  std::this_thread::sleep_for(std::chrono::milliseconds(500));
  p.signal(SIGTERM);
  LONGS_EQUAL_TEXT(3, p.wait(), (read_file(out) + read_file(err)).c_str());
  CHECK(read_file(out).find("stopped by a signal: taking the arm back") != std::string::npos);
  CHECK(read_file(out).find("the arm is back where it started") != std::string::npos);
  CHECK(read_file(err).find("nothing written") != std::string::npos);
  STRCMP_EQUAL(text.c_str(), read_file(cfg).c_str());
}
