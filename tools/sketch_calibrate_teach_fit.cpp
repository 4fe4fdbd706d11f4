// The teach-in's check of its points against each other and the calibration it writes
// (sketch_calibrate_teach.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <sstream>

#include "common/cli_support.hpp"
#include "common/yaml_edit.hpp"
#include "sketch_calibrate_teach.hpp"
#include "sketchbot/hal/backends/setup.hpp"

namespace sketchbot::tools::teach {

// Each point against a rigid fit of the others (rigid whatever the fit: a table does not
// stretch, and an affine fit of the others bends to a bad point as readily as to a good one).
// The worst is flagged while it stands out (over 1 mm and 2.5 times the median), and the check
// runs again without it, as long as four points remain. Prints the residuals; returns how many
// points disagree, and the largest residual predicted by the others in `largest`.
int check_points(const TeachOptions& o, const std::vector<kinematics::CalibrationPair>& pairs,
                 const kinematics::CalibrationResult& r, double& largest) {
  std::vector<double> direct(pairs.size(), 0.0), loo(pairs.size(), 0.0);
  std::vector<bool> odd(pairs.size(), false);
  auto rigid_without = [&](std::size_t skip) {
    std::vector<kinematics::CalibrationPair> use;
    for (std::size_t j = 0; j < pairs.size(); ++j) {
      if (j != skip && !odd[j]) use.push_back(pairs[j]);
    }
    return kinematics::fit(kinematics::CalibrationMethod::rigid, use);
  };
  auto residual = [&](const kinematics::CalibrationResult& f, std::size_t k) {
    return f.status == kinematics::CalibrationStatus::ok
               ? (f.map.apply(pairs[k].table_m) - pairs[k].robot_m).norm()
               : std::nan("");
  };
  for (std::size_t k = 0; k < pairs.size(); ++k)
    direct[k] = (r.map.apply(pairs[k].table_m) - pairs[k].robot_m).norm();
  std::size_t left = pairs.size();
  double worst_loo = 0;
  while (true) {
    std::vector<double> kept;
    std::size_t worst = 0;
    for (std::size_t k = 0; k < pairs.size(); ++k) {
      if (odd[k]) continue;
      loo[k] = residual(rigid_without(k), k);  // NaN: the others cannot be fitted alone
      if (std::isnan(loo[k])) continue;
      kept.push_back(loo[k]);
      if (odd[worst] || std::isnan(loo[worst]) || loo[k] > loo[worst]) worst = k;
    }
    if (kept.empty()) break;
    std::sort(kept.begin(), kept.end());
    worst_loo = kept.back();
    const double median = kept[kept.size() / 2];
    if (left <= 4 || loo[worst] <= std::max(1e-3, 2.5 * median)) break;
    odd[worst] = true;
    --left;
  }
  // A flagged point: how far it is from a rigid fit of the points kept.
  const kinematics::CalibrationResult kept_fit = rigid_without(pairs.size());
  int disagree = 0;
  std::printf("residuals (mm): fitted | predicted by a rigid fit of the others\n");
  for (std::size_t k = 0; k < pairs.size(); ++k) {
    if (odd[k]) loo[k] = residual(kept_fit, k);
    disagree += odd[k] ? 1 : 0;
    const std::string pred = std::isnan(loo[k]) ? "     -" : fmt("%6.3f", loo[k] * 1e3);
    std::printf("  point %zu (%.1f, %.1f): %6.3f | %s%s\n", k + 1, o.points[k][0] * 1e3,
                o.points[k][1] * 1e3, direct[k] * 1e3, pred.c_str(),
                odd[k] ? "   <- disagrees with the others: teach it again" : "");
  }
  bool any = false;
  for (double v : loo) {
    if (std::isnan(v)) continue;
    largest = any ? std::max(largest, v) : v;
    any = true;
  }
  if (!any) largest = worst_loo;
  return disagree;
}

// The calibration block (printed, or with --write put into the set-up) and --pairs' file.
int write_calibration(const TeachOptions& o, const std::vector<kinematics::CalibrationPair>& pairs,
                      const kinematics::CalibrationResult& r, double largest, int disagree) {
  std::ostringstream yaml;
  yaml << "# sketch-calibrate teach: " << o.method_name << " fit of " << pairs.size()
       << " taught points; largest residual predicted by the others " << fmt("%.2f", largest * 1e3)
       << " mm\n";
  yaml << "calibration:\n  table_to_robot:\n";
  for (int i = 0; i < 3; ++i) {
    yaml << "    - [" << fmt("%.9f", r.map.a(i, 0)) << ", " << fmt("%.9f", r.map.a(i, 1)) << ", "
         << fmt("%.9f", r.map.a(i, 2)) << ", " << fmt("%.9f", r.map.t[i]) << "]\n";
  }
  if (!o.pairs_path.empty()) {
    std::string csv = "table_x,table_y,table_z,robot_x,robot_y,robot_z\n";
    for (const auto& p : pairs) {
      appendf(csv, "%.6f,%.6f,%.6f,%.6f,%.6f,%.6f\n", p.table_m.x(), p.table_m.y(), p.table_m.z(),
              p.robot_m.x(), p.robot_m.y(), p.robot_m.z());
    }
    if (const Result<> w = write_file_atomically(o.pairs_path, csv); !w) {
      std::fprintf(stderr, "sketch-calibrate teach: %s\n", w.error().c_str());
      return 1;
    }
  }
  if (disagree > 0) {
    std::fprintf(stderr,
                 "sketch-calibrate teach: %d point(s) disagree with the others: not written; "
                 "teach again\n",
                 disagree);
    std::fputs(yaml.str().c_str(), stdout);
    return 1;
  }
  if (!o.write) {
    std::fputs(yaml.str().c_str(), stdout);
    return 0;
  }
  // The block without its comment line goes into the file; the comment above it stays.
  const std::string block = yaml.str().substr(yaml.str().find("calibration:"));
  const std::string edited = replace_yaml_block(read_file(o.config_path), "calibration", block);
  config::Diagnostics check(o.config_path);
  if (!hal::backends::parse_setup(edited, check)) {
    std::fprintf(stderr, "sketch-calibrate teach: %s not changed: %s", o.config_path.c_str(),
                 check.format_all().c_str());
    return 1;
  }
  if (const Result<> w = write_file_atomically(o.config_path, edited); !w) {
    std::fprintf(stderr, "sketch-calibrate teach: %s\n", w.error().c_str());
    return 1;
  }
  std::printf("sketch-calibrate teach: %s: calibration written\n", o.config_path.c_str());
  return 0;
}

}  // namespace sketchbot::tools::teach
