// sketch-calibrate: fit the table→robot calibration from measured point pairs.
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <optional>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "identify/identify.hpp"
#include "sketch_calibrate_teach.hpp"
#include "sketchbot/kinematics/calibration.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::kinematics;
using sketchbot::tools::fmt;

constexpr const char* kHead =
    "usage: sketch-calibrate PAIRS.csv [--method four-point|lsq|rigid] [--holdout K]\n"
    "                        [-o CALIBRATION.yaml]\n"
    "       sketch-calibrate teach --config FILE ...   (teach the points by hand: teach --help)\n"
    "       sketch-calibrate identify --config FILE ...   (measure the servos: identify --help)\n"
    "\n"
    "Fits the table->robot map p_robot = A*p_table + t (paper eq. 9-14) from point pairs and\n"
    "reports per-axis residuals on pairs the fit did not see, as in the paper's Table 3.\n"
    "\n"
    "  PAIRS.csv                rows table_x,table_y,table_z,robot_x,robot_y,robot_z (metres);\n"
    "                           a header line is skipped\n";

constexpr const char* kTail =
    "\n"
    "Exit codes: 0 ok, 1 bad input or a failed fit (nothing is written), 2 usage error.\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "sketch-calibrate: %s\n", msg.c_str());
  return 2;
}

struct CalibrateArgs {
  std::string input, output;
  long long holdout = -1;
  kinematics::CalibrationMethod method = kinematics::CalibrationMethod::lsq;
};

const char* method_word(kinematics::CalibrationMethod m) {
  switch (m) {
    case kinematics::CalibrationMethod::four_point:
      return "four-point";
    case kinematics::CalibrationMethod::rigid:
      return "rigid";
    default:
      return "lsq";
  }
}

// The command line, declared once; -1 to go on, else the exit code.
int parse_calibrate_args(const std::vector<std::string_view>& args, CalibrateArgs& c) {
  using kinematics::CalibrationMethod;
  bool help = false;
  tools::Flags flags(kHead, kTail);
  flags
      .add("--method", "M",
           "four-point (the paper's exact solve of 4 pairs; singular for points on a flat "
           "table), lsq (least squares, n >= 4; handles a flat table; default), rigid (rotation "
           "+ translation only, n >= 3)",
           tools::choice(c.method,
                         {{"four-point", CalibrationMethod::four_point},
                          {"lsq", CalibrationMethod::lsq},
                          {"rigid", CalibrationMethod::rigid}},
                         "four-point, lsq or rigid"))
      .add("--holdout", "K",
           "fit on all but the last K pairs and report residuals on those K; default: "
           "leave-one-out (every pair predicted by a fit of the others); four-point: fits the "
           "first 4 and holds out the rest",
           tools::integer(c.holdout, 1, 1'000'000))
      .add("-o, --output", "FILE",
           "write the calibration block as YAML (atomically); default: stdout",
           tools::text(c.output))
      .on("-h, --help", "this text", help);
  if (const int rc = tools::read_command_line(
          flags, args, help, tools::one(c.input, "CSV file of pairs"), "sketch-calibrate");
      rc >= 0)
    return rc;
  if (c.input.empty()) return usage_error("give the CSV file of point pairs (see --help)");
  return -1;
}

// The point pairs of the CSV file; every bad line is said with its number.
int read_pairs(const CalibrateArgs& c, std::vector<CalibrationPair>& pairs) {
  std::ifstream in(c.input);
  if (!in) {
    std::fprintf(stderr, "%s: cannot open\n", c.input.c_str());
    return 1;
  }
  bool bad = false;
  std::string line;
  for (long n = 1; std::getline(in, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (n == 1 && tools::looks_like_header(line)) continue;
    const auto row = tools::parse_number_row(line);
    if (row && row->size() != 6) {
      std::fprintf(stderr, "%s:%ld: expected 6 values, got %zu\n", c.input.c_str(), n, row->size());
      bad = true;
      continue;
    }
    if (!row) {
      std::fprintf(stderr, "%s:%ld: %s\n", c.input.c_str(), n, row.error().c_str());
      bad = true;
      continue;
    }
    const auto& v = *row;
    pairs.push_back({Eigen::Vector3d(v[0], v[1], v[2]), Eigen::Vector3d(v[3], v[4], v[5])});
  }
  if (bad) return 1;

  return 0;
}

// The fit, and its residuals on the held-out pairs or by leave-one-out.
int fit_and_validate(CalibrateArgs& c, const std::vector<CalibrationPair>& pairs,
                     std::vector<CalibrationPair>& fit_set, CalibrationResult& r,
                     ResidualStats& stats, std::string& how) {
  // Which pairs fit, which validate.
  std::vector<CalibrationPair> test_set;
  fit_set = pairs;
  const bool four = c.method == kinematics::CalibrationMethod::four_point;
  if (four && c.holdout < 0) c.holdout = static_cast<long long>(pairs.size()) - 4;
  if (c.holdout > 0) {
    if (c.holdout >= static_cast<long long>(pairs.size())) {
      std::fprintf(stderr, "%s: %zu pairs cannot hold out %lld\n", c.input.c_str(), pairs.size(),
                   c.holdout);
      return 1;
    }
    const auto held = static_cast<std::ptrdiff_t>(c.holdout);
    fit_set.assign(pairs.begin(), pairs.end() - held);
    test_set.assign(pairs.end() - held, pairs.end());
  }
  r = fit(c.method, fit_set);
  if (r.status != CalibrationStatus::ok) {
    std::fprintf(stderr, "%s: %s fit failed (%.*s): %s\n", c.input.c_str(), method_word(c.method),
                 static_cast<int>(to_string(r.status).size()), to_string(r.status).data(),
                 r.message.c_str());
    return 1;
  }
  if (c.holdout > 0) {
    stats = residuals(r.map, test_set);
    how = "held-out " + std::to_string(test_set.size()) + " pairs";
  } else {
    const CrossValidation cv = leave_one_out(c.method, pairs);
    if (cv.status != CalibrationStatus::ok) {
      std::fprintf(stderr, "%s: leave-one-out failed: %s\n", c.input.c_str(), cv.message.c_str());
      return 1;
    }
    stats = cv.stats;
    how = "leave-one-out over " + std::to_string(pairs.size()) + " pairs";
  }

  return 0;
}

// The report (the paper's Table 3 gives cm²) and the calibration block, printed or written.
int report(const CalibrateArgs& c, const std::vector<CalibrationPair>& fit_set,
           const CalibrationResult& r, const ResidualStats& stats, const std::string& how) {
  std::printf("sketch-calibrate: %s fit of %zu pairs from %s\n", method_word(c.method),
              fit_set.size(), c.input.c_str());
  std::printf("residuals (predicted - measured), %s, in cm^2:\n", how.c_str());
  std::printf("  axis        MSE    variance\n");
  const char* axis[] = {"x", "y", "z"};
  for (int k = 0; k < 3; ++k) {
    std::printf("  %s    %10.4f  %10.4f\n", axis[k], stats.mse[k] * 1e4, stats.variance[k] * 1e4);
  }
  std::printf("  max error %.3f mm\n", stats.max_error_m * 1e3);

  std::ostringstream yaml;
  yaml << "# sketch-calibrate: " << method_word(c.method) << " fit of " << fit_set.size()
       << " pairs from " << c.input << "; " << how << ": MSE x " << fmt("%.3e", stats.mse[0])
       << ", y " << fmt("%.3e", stats.mse[1]) << ", z " << fmt("%.3e", stats.mse[2]) << " m^2\n";
  yaml << "calibration:\n  table_to_robot:\n";
  for (int i = 0; i < 3; ++i) {
    yaml << "    - [" << fmt("%.9f", r.map.a(i, 0)) << ", " << fmt("%.9f", r.map.a(i, 1)) << ", "
         << fmt("%.9f", r.map.a(i, 2)) << ", " << fmt("%.9f", r.map.t[i]) << "]\n";
  }
  if (c.output.empty()) {
    std::fputs(yaml.str().c_str(), stdout);
  } else {
    const Result<> w = tools::write_file_atomically(c.output, yaml.str());
    if (!w) {
      std::fprintf(stderr, "sketch-calibrate: %s\n", w.error().c_str());
      return 1;
    }
    std::printf("wrote %s\n", c.output.c_str());
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string_view> args(argv + 1, argv + argc);
  if (!args.empty() && args.front() == "teach") {
    return tools::run_teach(std::span<const std::string_view>(args).subspan(1));
  }
  if (!args.empty() && args.front() == "identify") {
    return tools::run_identify(std::span<const std::string_view>(args).subspan(1));
  }
  CalibrateArgs c;
  if (int rc = parse_calibrate_args(args, c); rc >= 0) return rc;
  std::vector<CalibrationPair> pairs;
  if (int rc = read_pairs(c, pairs)) return rc;
  std::vector<CalibrationPair> fit_set;
  CalibrationResult r;
  ResidualStats stats;
  std::string how;
  if (int rc = fit_and_validate(c, pairs, fit_set, r, stats, how)) return rc;
  return report(c, fit_set, r, stats, how);
}
