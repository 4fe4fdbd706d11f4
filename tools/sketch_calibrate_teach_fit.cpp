// The teach-in's points: read or chosen and checked before anything moves, checked against
// each other once taught; and the calibration it writes (sketch_calibrate_teach.hpp).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <sstream>

#include "common/cli_support.hpp"
#include "common/yaml_edit.hpp"
#include "sketch_calibrate_teach.hpp"
#include "sketchbot/hal/backends/setup.hpp"

namespace sketchbot::tools::teach {

namespace {

// Why a set of table points cannot fix a calibration, or "".
std::string points_problem(const std::vector<std::array<double, 2>>& p, std::size_t need) {
  if (p.size() < need) {
    return "needs at least " + std::to_string(need) + " points; got " + std::to_string(p.size());
  }
  // Collinear: every point within 1 mm of the line through the two farthest apart.
  std::size_t a = 0, b = 1;
  double far = -1;
  for (std::size_t i = 0; i < p.size(); ++i) {
    for (std::size_t j = i + 1; j < p.size(); ++j) {
      const double d = std::hypot(p[j][0] - p[i][0], p[j][1] - p[i][1]);
      if (d > far) {
        far = d;
        a = i;
        b = j;
      }
    }
  }
  if (far < 0.01) return "the points lie within 10 mm of each other: spread them over the table";
  double off = 0;
  const double ux = (p[b][0] - p[a][0]) / far, uy = (p[b][1] - p[a][1]) / far;
  for (const auto& q : p) {
    off = std::max(off, std::abs((q[0] - p[a][0]) * uy - (q[1] - p[a][1]) * ux));
  }
  if (off < 0.005) {
    return "the points are collinear (all within " + std::to_string(off * 1e3).substr(0, 4) +
           " mm of one line): a line cannot fix the table's rotation about it";
  }
  return "";
}

}  // namespace

bool parse_xy(const std::string& s, std::array<double, 2>& out) {
  char* end = nullptr;
  out[0] = std::strtod(s.c_str(), &end);
  if (end == s.c_str() || *end != ',') return false;
  const char* y = end + 1;
  out[1] = std::strtod(y, &end);
  return end != y && (*end == '\0' || *end == '\r') && std::isfinite(out[0]) &&
         std::isfinite(out[1]);
}

// The table points: --points' file, --at's, or the region's corners 10 mm in and its centre.
int load_points(TeachOptions& o, const config::RobotConfig& cfg) {
  if (!o.points_path.empty()) {
    std::istringstream in(read_file(o.points_path));
    std::string line;
    for (int n = 1; std::getline(in, line); ++n) {
      if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
      if (n == 1 && looks_like_header(line)) continue;
      std::array<double, 2> p{};
      if (!parse_xy(line, p)) {
        std::fprintf(stderr, "%s:%d: expected x,y in metres, got '%s'\n", o.points_path.c_str(), n,
                     line.c_str());
        return 1;
      }
      o.points.push_back(p);
    }
  }
  if (o.points.empty()) {
    const config::TableConfig& t = cfg.table;
    const double in = 0.01;
    o.points = {{t.x_min_m + in, t.y_min_m + in},
                {t.x_max_m - in, t.y_min_m + in},
                {t.x_max_m - in, t.y_max_m - in},
                {t.x_min_m + in, t.y_max_m - in},
                {(t.x_min_m + t.x_max_m) / 2, (t.y_min_m + t.y_max_m) / 2}};
  }
  // Checked before anything moves: enough points, and not on one line. One more than the fit
  // needs, so that each point can be checked against a fit of the others.
  if (const std::string why = points_problem(o.points, o.method_name == "rigid" ? 4 : 5);
      !why.empty()) {
    std::fprintf(stderr, "sketch-calibrate teach: refused: %s\n", why.c_str());
    return 1;
  }
  return 0;
}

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
  if (const std::string why = write_setup_checked(o.config_path, edited); !why.empty()) {
    std::fprintf(stderr, "sketch-calibrate teach: %s not changed: %s", o.config_path.c_str(),
                 why.c_str());
    return 1;
  }
  std::printf("sketch-calibrate teach: %s: calibration written\n", o.config_path.c_str());
  return 0;
}

}  // namespace sketchbot::tools::teach
