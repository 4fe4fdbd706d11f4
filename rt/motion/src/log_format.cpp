#include "sketchbot/motion/log_format.hpp"

#include <charconv>
#include <cmath>
#include <cstdio>

namespace sketchbot::motion {
namespace {

struct Field {
  std::string_view text;
  int column = 1;  // 1-based
};

std::vector<Field> split(std::string_view line) {
  std::vector<Field> out;
  std::size_t start = 0;
  for (;;) {
    const std::size_t comma = line.find(',', start);
    const std::size_t end = comma == std::string_view::npos ? line.size() : comma;
    out.push_back({line.substr(start, end - start), static_cast<int>(start) + 1});
    if (comma == std::string_view::npos) break;
    start = comma + 1;
  }
  return out;
}

bool number(std::string_view s, double& v) {
  auto [p, ec] = std::from_chars(s.data(), s.data() + s.size(), v);
  return ec == std::errc() && p == s.data() + s.size() && std::isfinite(v);
}

constexpr std::array<const char*, 10> kPhaseNames = {"approach",  "draw",  "return",   "stop-lift",
                                                     "stop-hold", "rest",  "finished", "pause",
                                                     "probe",     "change"};
constexpr std::array<const char*, 3> kStatusNames = {"ok", "degraded", "fault"};
constexpr std::array<const char*, 3> kRef = {"ref_x_m", "ref_y_m", "ref_z_m"};
constexpr std::array<const char*, 3> kMeas = {"meas_x_m", "meas_y_m", "meas_z_m"};

// The enum value whose name (its index in `names`) is `s`.
template <class E, std::size_t N>
bool parse_name(const std::array<const char*, N>& names, std::string_view s, E& out) noexcept {
  for (std::size_t i = 0; i < N; ++i) {
    if (s == names[i]) {
      out = static_cast<E>(i);
      return true;
    }
  }
  return false;
}

// Appends printf output at buf[at]; false when it does not fit.
bool put(char* buf, std::size_t size, std::size_t& at, const char* fmt, double v) noexcept {
  if (at >= size) return false;
  const int n = std::snprintf(buf + at, size - at, fmt, v);
  if (n < 0 || static_cast<std::size_t>(n) >= size - at) return false;
  at += static_cast<std::size_t>(n);
  return true;
}

}  // namespace

const char* to_string(Phase p) noexcept {
  const auto i = static_cast<std::size_t>(p);
  return i < kPhaseNames.size() ? kPhaseNames[i] : "?";
}

bool parse_phase(std::string_view s, Phase& p) noexcept {
  return parse_name(kPhaseNames, s, p);
}

const char* to_string(LinkStatus s) noexcept {
  const auto i = static_cast<std::size_t>(s);
  return i < kStatusNames.size() ? kStatusNames[i] : "?";
}

bool parse_link_status(std::string_view s, LinkStatus& out) noexcept {
  return parse_name(kStatusNames, s, out);
}

std::string log_header(std::span<const std::string> joint_names) {
  std::string head = "t_s,phase,stroke,pen_down,status";
  for (const char* what : {"q_ref_", "q_", "effort_"}) {
    for (const std::string& n : joint_names) head += std::string(",") + what + n;
  }
  for (const char* c : kRef) head += std::string(",") + c;
  for (const char* c : kMeas) head += std::string(",") + c;
  head += ",cycle,hot_joint,hot_status,hot_c,button\n";
  return head;
}

std::size_t format_log_row(const LogRecord& r, std::size_t joints, char* buf,
                           std::size_t size) noexcept {
  if (joints > kMaxJoints || size == 0) return 0;
  const int n = std::snprintf(buf, size, "%.4f,%s,%d,%d,%s", r.t_s, to_string(r.phase), r.stroke,
                              r.pen_down, to_string(r.status));
  if (n < 0 || static_cast<std::size_t>(n) >= size) return 0;
  std::size_t at = static_cast<std::size_t>(n);
  for (const auto* arr : {&r.q_ref, &r.q, &r.effort}) {
    for (std::size_t i = 0; i < joints; ++i) {
      if (!put(buf, size, at, ",%.6f", (*arr)[i])) return 0;
    }
  }
  for (double v : r.p_ref_m) {
    if (!put(buf, size, at, ",%.6f", v)) return 0;
  }
  for (double v : r.p_meas_m) {
    if (!put(buf, size, at, ",%.6f", v)) return 0;
  }
  if (at >= size) return 0;
  const int c = std::snprintf(buf + at, size - at, ",%llu,%d,%d,%.1f,%d",
                              static_cast<unsigned long long>(r.cycle), r.hot_joint, r.hot_status,
                              r.hot_c, r.button);
  if (c < 0 || static_cast<std::size_t>(c) >= size - at) return 0;
  at += static_cast<std::size_t>(c);
  if (at + 1 >= size) return 0;
  buf[at++] = '\n';
  buf[at] = '\0';
  return at;
}

bool parse_log_header(std::string_view line, LogLayout& l, config::Diagnostics& diag) {
  l = LogLayout{};
  const std::vector<Field> f = split(line);
  l.columns = f.size();
  for (std::size_t i = 0; i < f.size(); ++i) {
    const std::string_view c = f[i].text;
    if (c == "t_s") l.t = i;
    if (c == "phase") l.phase = i;
    if (c == "stroke") l.stroke = i;
    if (c == "pen_down") l.pen_down = i;
    if (c == "status") l.status = i;
    if (c == "cycle") l.cycle = i;
    if (c == "button") l.button = i;
    for (std::size_t k = 0; k < 3; ++k) {
      if (c == kRef[k]) l.ref[k] = i;
      if (c == kMeas[k]) l.meas[k] = i;
    }
    if (c.starts_with("q_ref_")) {
      l.joints.emplace_back(c.substr(6));
      l.q_ref.push_back(i);
    }
  }
  if (l.joints.size() > kMaxJoints) {
    diag.error({1, 1}, "more than " + std::to_string(kMaxJoints) + " joints");
    return false;
  }
  for (const std::string& name : l.joints) {
    std::size_t q = LogLayout::npos, e = LogLayout::npos;
    for (std::size_t i = 0; i < f.size(); ++i) {
      if (f[i].text == "q_" + name) q = i;
      if (f[i].text == "effort_" + name) e = i;
    }
    l.q.push_back(q);
    l.effort.push_back(e);
  }
  const std::pair<const char*, std::size_t> required[] = {
      {"t_s", l.t},          {"phase", l.phase},   {"stroke", l.stroke}, {"pen_down", l.pen_down},
      {kRef[0], l.ref[0]},   {kRef[1], l.ref[1]},  {kRef[2], l.ref[2]},  {kMeas[0], l.meas[0]},
      {kMeas[1], l.meas[1]}, {kMeas[2], l.meas[2]}};
  for (const auto& [name, at] : required) {
    if (at == LogLayout::npos) {
      diag.error({1, 1}, std::string("not a sketchd log: no column '") + name + "'");
      return false;
    }
  }
  return true;
}

bool parse_log_row(const LogLayout& l, std::string_view line, int line_no, LogRecord& r,
                   config::Diagnostics& diag) {
  const std::vector<Field> f = split(line);
  if (f.size() != l.columns) {
    diag.error({line_no, 1}, "expected " + std::to_string(l.columns) + " fields, found " +
                                 std::to_string(f.size()));
    return false;
  }
  auto num = [&](std::size_t col, const char* name, double& v) {
    if (number(f[col].text, v)) return true;
    diag.error({line_no, f[col].column},
               std::string(name) + ": '" + std::string(f[col].text) + "' is not a finite number");
    return false;
  };
  auto joint_col = [&](const char* prefix, std::size_t i) { return prefix + l.joints[i]; };
  r = LogRecord{};
  double stroke = 0, pen = 0;
  if (!num(l.t, "t_s", r.t_s) || !num(l.stroke, "stroke", stroke) ||
      !num(l.pen_down, "pen_down", pen)) {
    return false;
  }
  if (stroke != std::floor(stroke) || stroke < -1 || stroke > 2e9) {
    diag.error({line_no, f[l.stroke].column},
               "stroke: '" + std::string(f[l.stroke].text) + "' is not a stroke index");
    return false;
  }
  r.stroke = static_cast<std::int32_t>(stroke);
  r.pen_down = pen != 0 ? 1 : 0;
  if (l.cycle != LogLayout::npos) {
    double cycle = 0;
    if (!num(l.cycle, "cycle", cycle)) return false;
    if (cycle != std::floor(cycle) || cycle < 0 || cycle > 9e15) {
      diag.error({line_no, f[l.cycle].column},
                 "cycle: '" + std::string(f[l.cycle].text) + "' is not a cycle number");
      return false;
    }
    r.cycle = static_cast<std::uint64_t>(cycle);
  }
  if (l.button != LogLayout::npos) {
    double b = 0;
    if (!num(l.button, "button", b)) return false;
    if (b != 0 && b != 1 && b != 2) {
      diag.error({line_no, f[l.button].column},
                 "button: '" + std::string(f[l.button].text) + "' is not 0, 1 or 2");
      return false;
    }
    r.button = static_cast<std::uint8_t>(b);
  }
  if (!parse_phase(f[l.phase].text, r.phase)) {
    diag.error({line_no, f[l.phase].column},
               "phase: '" + std::string(f[l.phase].text) + "' is not a phase");
    return false;
  }
  if (l.status != LogLayout::npos && !parse_link_status(f[l.status].text, r.status)) {
    diag.error({line_no, f[l.status].column},
               "status: '" + std::string(f[l.status].text) + "' is not ok, degraded or fault");
    return false;
  }
  for (std::size_t k = 0; k < 3; ++k) {
    if (!num(l.ref[k], kRef[k], r.p_ref_m[k]) || !num(l.meas[k], kMeas[k], r.p_meas_m[k])) {
      return false;
    }
  }
  for (std::size_t i = 0; i < l.joints.size(); ++i) {
    if (!num(l.q_ref[i], joint_col("q_ref_", i).c_str(), r.q_ref[i])) return false;
    if (l.q[i] != LogLayout::npos && !num(l.q[i], joint_col("q_", i).c_str(), r.q[i])) return false;
    if (l.effort[i] != LogLayout::npos &&
        !num(l.effort[i], joint_col("effort_", i).c_str(), r.effort[i]))
      return false;
  }
  return true;
}

}  // namespace sketchbot::motion
