// The table, calibration and tool sections.
#include <cmath>

#include "sections.hpp"

namespace sketchbot::config::sections {
namespace {

constexpr Choice<kinematics::CalibrationMethod> kMethods[] = {
    {"four-point", kinematics::CalibrationMethod::four_point},
    {"lsq", kinematics::CalibrationMethod::lsq},
    {"rigid", kinematics::CalibrationMethod::rigid},
};

void read_transform(Reader& r, const Node& transform, const std::string& path,
                    CalibrationConfig& c) {
  if (r.list(transform, path) && transform.items.size() != 3) {
    r.error(transform, path,
            "expected 3 rows [a, b, c, t] of the affine transform, got " +
                std::to_string(transform.items.size()));
    return;
  }
  if (transform.kind != NodeKind::sequence) return;
  std::array<std::array<double, 4>, 3> t{};
  bool ok = true;
  for (std::size_t i = 0; i < 3; ++i) {
    auto row = r.numbers<4>(*transform.items[i], Reader::item_path(path, i));
    if (row)
      t[i] = *row;
    else
      ok = false;
  }
  if (!ok) return;
  const double det = t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[2][1]) -
                     t[0][1] * (t[1][0] * t[2][2] - t[1][2] * t[2][0]) +
                     t[0][2] * (t[1][0] * t[2][1] - t[1][1] * t[2][0]);
  if (std::abs(det) < 1e-9) {
    r.error(transform, path,
            "the 3x3 part is singular (determinant " + std::to_string(det) + "): not a transform");
  } else {
    c.table_to_robot = t;
  }
}

void read_pairs(Reader& r, const Node& pairs, const std::string& path, CalibrationConfig& c) {
  if (!r.list(pairs, path)) return;
  for (std::size_t i = 0; i < pairs.items.size(); ++i) {
    const Node& item = *pairs.items[i];
    MapReader pm(r, item, Reader::item_path(path, i), item.mark);
    if (!pm.valid()) continue;
    PointPair p;
    bool ok = true;
    for (auto [key, out] : {std::pair{"table", &p.table_m}, std::pair{"robot", &p.robot_m}}) {
      const Node* v = pm.required(key);
      auto a = v != nullptr ? r.numbers<3>(*v, pm.path(key)) : std::nullopt;
      if (a)
        *out = *a;
      else
        ok = false;
    }
    pm.finish();
    if (ok) c.point_pairs.push_back(p);
  }
  const std::size_t n = pairs.items.size();
  const bool four = c.method == kinematics::CalibrationMethod::four_point;
  if ((four && n != 4) || (!four && n < 4)) {
    r.error(pairs, path,
            std::string("method ") + std::string(to_string(c.method)) + " needs " +
                (four ? "exactly" : "at least") + " 4 point pairs, got " + std::to_string(n));
  }
}

}  // namespace

std::string_view calibration_method_name(kinematics::CalibrationMethod m) {
  return name_of<kinematics::CalibrationMethod>(kMethods, m);
}

void read_table(MapReader& m, TableConfig& t) {
  Reader& r = m.reader();
  if (auto region = m.required_map("region_m")) {
    auto span = [&](std::string_view key, double& lo, double& hi) {
      const Node* v = region->required(key);
      if (v == nullptr) return;
      if (auto s = r.numbers<2>(*v, region->path(key))) {
        if ((*s)[0] >= (*s)[1]) {
          r.error(*v, region->path(key), "expected [min, max] with min < max (zero-size region)");
        } else {
          lo = (*s)[0];
          hi = (*s)[1];
        }
      }
    };
    span("x", t.x_min_m, t.x_max_m);
    span("y", t.y_min_m, t.y_max_m);
    region->finish();
  }
  read_numbers<TableConfig>(
      m, t,
      {
          {"drawing_height_m", &TableConfig::drawing_height_m, -kMaxLength_m, kMaxLength_m, false,
           Need::required},
          {"pen_up_lift_m", &TableConfig::pen_up_lift_m, 0.0, 0.2, true, Need::required},
      });
  m.finish();
}

void read_calibration(MapReader& m, CalibrationConfig& c) {
  Reader& r = m.reader();
  const Node* transform = m.optional("table_to_robot");
  const Node* pairs = m.optional("point_pairs");
  const Node* method = m.optional("method");
  if ((transform == nullptr) == (pairs == nullptr)) {
    r.diag().error(m.mark(), m.path() +
                                 ": expected exactly one of 'table_to_robot' (a 3x4 "
                                 "transform) or 'point_pairs'");
  }
  if (transform != nullptr) {
    read_transform(r, *transform, m.path("table_to_robot"), c);
    if (method != nullptr) {
      r.error(*method, m.path("method"), "'method' goes with 'point_pairs', not a transform");
    }
  }
  if (pairs != nullptr) {
    if (method != nullptr) {
      if (auto x = r.choice<kinematics::CalibrationMethod>(*method, m.path("method"), kMethods)) {
        c.method = *x;
      }
    }
    read_pairs(r, *pairs, m.path("point_pairs"), c);
  }
  m.finish();
}

void read_tool(MapReader& m, ToolConfig& t) {
  Reader& r = m.reader();
  if (const Node* v = m.optional("pen_offset_m")) {
    if (auto a = r.numbers<3>(*v, m.path("pen_offset_m"))) {
      bool ok = true;
      for (double x : *a) ok = ok && std::abs(x) <= 0.5;
      if (!ok) {
        r.error(*v, m.path("pen_offset_m"), "a pen offset over 0.5 m is not a pen");
      } else {
        t.pen_offset_m = *a;
      }
    }
  }
  m.finish();
}

}  // namespace sketchbot::config::sections
