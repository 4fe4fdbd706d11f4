// A sketchd log read back as the system tests check it: each row's phase, stroke, whether the pen
// is down, and the reference and measured pen positions (table frame), by the header's column
// names.
#pragma once

#include <array>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "support/process.hpp"

namespace sketchbot::test {

struct Row {
  std::string phase;
  int stroke = -1;
  bool pen_down = false;
  std::array<double, 3> ref{}, meas{};
};

inline std::vector<Row> read_log(const std::string& path) {
  std::istringstream in(read_file(path));
  std::string line;
  std::getline(in, line);
  std::map<std::string, std::size_t> col;
  {
    std::stringstream h(line);
    std::string name;
    for (std::size_t i = 0; std::getline(h, name, ','); ++i) col[name] = i;
  }
  std::vector<Row> rows;
  while (std::getline(in, line)) {
    std::vector<std::string> f;
    std::stringstream l(line);
    std::string v;
    while (std::getline(l, v, ',')) f.push_back(v);
    Row r;
    r.phase = f[col["phase"]];
    r.stroke = std::stoi(f[col["stroke"]]);
    r.pen_down = f[col["pen_down"]] == "1";
    const char* axes[] = {"x", "y", "z"};
    for (std::size_t k = 0; k < 3; ++k) {
      r.ref[k] = std::stod(f[col[std::string("ref_") + axes[k] + "_m"]]);
      r.meas[k] = std::stod(f[col[std::string("meas_") + axes[k] + "_m"]]);
    }
    rows.push_back(r);
  }
  return rows;
}

}  // namespace sketchbot::test
