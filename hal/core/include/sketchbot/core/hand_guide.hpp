// A simulator's "hand": joints moved along a script as if a person pushed the arm, for testing
// teach-in calibration (sketch-calibrate teach) without a person. The script is a CSV file,
//
//   t_s,<joint>,<joint>,...      (a header naming the set-up's joints)
//   0.0,0.10,-0.35,...           (joint angles in radians at that time)
//
// linear between rows, held after the last. A simulator that follows it sets the joint where
// the script says (plus white noise of `noise_rad`), whatever its motors command: a hand
// stronger than the arm. Loading is start-up code; at() is real-time safe.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::core {

/// One joint's part of a script.
struct GuideTrack {
  std::vector<double> t_s, q_rad;
  [[nodiscard]] bool empty() const noexcept { return t_s.empty(); }
  /// The angle at time t (seconds since the simulator started).
  [[nodiscard]] double at(double t) const noexcept {
    if (t <= t_s.front()) return q_rad.front();
    if (t >= t_s.back()) return q_rad.back();
    const auto hi = std::upper_bound(t_s.begin(), t_s.end(), t);
    const std::size_t k = static_cast<std::size_t>(hi - t_s.begin());
    const double u = (t - t_s[k - 1]) / (t_s[k] - t_s[k - 1]);
    return q_rad[k - 1] + u * (q_rad[k] - q_rad[k - 1]);
  }
};

/// A whole script: a track per joint named in its header.
struct HandGuide {
  std::vector<std::string> joints;
  std::vector<GuideTrack> tracks;
  double noise_rad = 0;
  /// The track of a joint, or null when the script does not move it.
  [[nodiscard]] const GuideTrack* track(const std::string& joint) const noexcept {
    for (std::size_t i = 0; i < joints.size(); ++i) {
      if (joints[i] == joint) return &tracks[i];
    }
    return nullptr;
  }
};

/// Reads a script; errors name the file and line.
inline Result<HandGuide> load_hand_guide(const std::string& path) {
  std::ifstream in(path);
  if (!in) return fail(path + ": cannot open the hand-guide script");
  HandGuide g;
  std::string line;
  if (!std::getline(in, line)) return fail(path + ":1: empty: expected a header t_s,<joint>,...");
  {
    std::stringstream h(line);
    std::string name;
    std::getline(h, name, ',');
    if (name != "t_s") return fail(path + ":1: the header starts with t_s, not '" + name + "'");
    while (std::getline(h, name, ',')) {
      while (!name.empty() && (name.back() == '\r' || name.back() == ' ')) name.pop_back();
      g.joints.push_back(name);
    }
  }
  if (g.joints.empty()) return fail(path + ":1: no joints in the header");
  g.tracks.resize(g.joints.size());
  for (int n = 2; std::getline(in, line); ++n) {
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    std::stringstream r(line);
    std::string cell;
    std::vector<double> v;
    while (std::getline(r, cell, ',')) {
      char* end = nullptr;
      const double x = std::strtod(cell.c_str(), &end);
      while (end != nullptr && (*end == ' ' || *end == '\r')) ++end;
      if (cell.empty() || end == cell.c_str() || *end != '\0') {
        return fail(path + ":" + std::to_string(n) + ": '" + cell + "' is not a number");
      }
      if (!std::isfinite(x)) {
        return fail(path + ":" + std::to_string(n) + ": '" + cell +
                    "' is not a finite number (a hand moves the arm to angles, at times)");
      }
      v.push_back(x);
    }
    if (v.size() != g.joints.size() + 1) {
      return fail(path + ":" + std::to_string(n) + ": expected " +
                  std::to_string(g.joints.size() + 1) + " values, got " + std::to_string(v.size()));
    }
    if (!g.tracks[0].t_s.empty() && v[0] <= g.tracks[0].t_s.back()) {
      return fail(path + ":" + std::to_string(n) + ": time must increase");
    }
    for (std::size_t i = 0; i < g.joints.size(); ++i) {
      g.tracks[i].t_s.push_back(v[0]);
      g.tracks[i].q_rad.push_back(v[i + 1]);
    }
  }
  if (g.tracks[0].t_s.empty()) return fail(path + ": no rows after the header");
  return g;
}

}  // namespace sketchbot::core
