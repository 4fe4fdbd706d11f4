#include "sketchbot/hal/mit/mit_settings.hpp"

#include <cmath>
#include <cstdio>
#include <numbers>

namespace sketchbot::hal::mit {
namespace {

using config::MapReader;
using config::Need;
using config::Node;
using config::Reader;

constexpr config::Choice<mit::MitVariant> kVariants[] = {
    {"katz", mit::MitVariant::katz},
    {"cubemars", mit::MitVariant::cubemars},
    {"damiao", mit::MitVariant::damiao},
};
constexpr double kMaxAngle_rad = 4 * std::numbers::pi;
constexpr std::uint32_t kMaxStdCanId = 0x7FF;

std::string fmt(double x) {
  char b[32];
  std::snprintf(b, sizeof b, "%.4g", x);
  return b;
}

// [min, max] with min < max, both within ±limit.
void span(MapReader& m, std::string_view key, double limit, Need need, mit::Range& out) {
  const Node* v = need == Need::required ? m.required(key) : m.optional(key);
  if (v == nullptr) return;
  auto s = m.reader().numbers<2>(*v, m.path(key));
  if (!s) return;
  if (!((*s)[0] < (*s)[1]) || std::abs((*s)[0]) > limit || std::abs((*s)[1]) > limit) {
    m.reader().error(*v, m.path(key),
                     "expected [min, max] with min < max, within ±" + std::to_string(limit));
    return;
  }
  out = {(*s)[0], (*s)[1]};
}

void read_actuator(MapReader& m, MitJointSpec& s) {
  m.string("model", s.model);
  m.choice<mit::MitVariant>("variant", s.variant, kVariants, Need::required);
  span(m, "position_rad", 1000.0, Need::required, s.ranges.position_rad);
  span(m, "velocity_rad_s", 10000.0, Need::required, s.ranges.velocity_rad_s);
  span(m, "torque_nm", 10000.0, Need::required, s.ranges.torque_nm);
  span(m, "kp", 1e6, Need::optional, s.ranges.kp);
  span(m, "kd", 1e6, Need::optional, s.ranges.kd);
  m.finish();
}

// The actuator's ranges must carry what the joint will ask: its whole range of motion, its
// speed limit and the PID's largest effort.
void check_ranges(config::Diagnostics& diag, const config::JointConfig& j, const MitJointSpec& s,
                  const std::string& path) {
  const mit::MitRanges& a = s.ranges;
  const double k = s.gear_ratio;
  const double p_lo = s.offset_rad + s.direction * k * (s.direction > 0 ? j.min_rad : j.max_rad);
  const double p_hi = s.offset_rad + s.direction * k * (s.direction > 0 ? j.max_rad : j.min_rad);
  if (p_lo <= a.position_rad.min || p_hi >= a.position_rad.max) {
    diag.error(j.mark,
               path + ".actuator.position_rad: the joint's limits map to actuator angles [" +
                   fmt(p_lo) + ", " + fmt(p_hi) + "] rad, which the range [" +
                   fmt(a.position_rad.min) + ", " + fmt(a.position_rad.max) + "] does not contain");
  }
  const double v = j.max_speed_rad_s * k;
  if (v > a.velocity_rad_s.max || -v < a.velocity_rad_s.min) {
    diag.error(j.mark, path + ".actuator.velocity_rad_s: max_speed_rad_s maps to ±" + fmt(v) +
                           " rad/s at the actuator, outside its range");
  }
  const double t = j.pid.output_limit / k;
  if (t > a.torque_nm.max || -t < a.torque_nm.min) {
    diag.error(j.mark, path + ".actuator.torque_nm: pid.output_limit maps to ±" + fmt(t) +
                           " N·m at the actuator, outside its range");
  }
}

// Every supervisor check must be reachable, and the reply slots must fit in a cycle.
void check_supervision(config::Diagnostics& diag, const config::RobotConfig& cfg,
                       const MitBackendOptions& o, config::Mark reply_timeout_mark) {
  config::check_feedback_timeout_below(diag, cfg, o.silent_cycles, "backend.silent_cycles");
  // Joints sharing a reply id are polled in successive slots, each waiting up to
  // reply_timeout_s: together at most 80 % of the period, the rest for the cycle's work.
  std::size_t slots = 0;
  std::string shared;
  for (const MitJointSpec& a : o.joints) {
    std::size_t n = 0;
    std::string names;
    for (const MitJointSpec& b : o.joints) {
      if (b.reply_id != a.reply_id) continue;
      ++n;
      if (!names.empty()) names += ", ";
      names += b.name;
    }
    if (n > slots) {
      slots = n;
      shared = names + " share reply id " + std::to_string(a.reply_id);
    }
  }
  const double timeout_s = static_cast<double>(o.reply_timeout_ns) * 1e-9;
  const double busy = static_cast<double>(slots) * timeout_s;
  if (busy > 0.8 * cfg.loop.period_s + 1e-12) {
    char b[200];
    std::snprintf(b, sizeof b,
                  ": %zu reply slots x %g s = %g ms do not fit in 80 %% of the %g ms loop period",
                  slots, timeout_s, busy * 1e3, cfg.loop.period_s * 1e3);
    diag.error(reply_timeout_mark,
               "backend.reply_timeout_s" + std::string(b) + " (" + shared + ")");
  }
}

}  // namespace

bool check_ifname(Reader& r, const Node& v, const std::string& path, const std::string& name) {
  const bool bad_char = name.find_first_of("/ \t:") != std::string::npos;
  if (name.empty() || name.size() > 15 || bad_char) {
    r.error(v, path,
            "'" + name +
                "' is not a network interface name (1 to 15 characters, no '/', ':' or spaces)");
    return false;
  }
  return true;
}

MitArmSettings read_mit_settings(config::SetupReader& setup, std::string_view type) {
  MitArmSettings s;
  const config::RobotConfig& cfg = setup.config();
  config::Diagnostics& diag = setup.diag();
  s.mit.period_s = cfg.loop.period_s;
  s.mit.silent_cycles = 5;
  const auto joints = setup.joints();
  for (std::size_t i = 0; i < joints.size(); ++i) {
    MapReader& m = joints[i];
    const config::JointConfig& j = cfg.joints[i];
    const std::string path = Reader::item_path("joints", i);
    MitJointSpec spec;
    spec.name = j.name;
    const Node* id_node = m.optional("can_id");
    bool id_ok = false;
    if (id_node != nullptr) {
      if (auto x = setup.reader().integer_in(*id_node, m.path("can_id"), 0, kMaxStdCanId)) {
        spec.can_id = static_cast<std::uint32_t>(*x);
        id_ok = true;
      }
    }
    m.integer("can_reply_id", spec.reply_id, 0, kMaxStdCanId);
    config::read_direction(m, "direction", spec.direction);
    m.number("offset_rad", spec.offset_rad, -kMaxAngle_rad, kMaxAngle_rad);
    m.number_above("gear_ratio", spec.gear_ratio, 0.0, 1e4);
    const bool has_actuator = m.has("actuator");
    auto actuator = m.optional_map("actuator");
    if (actuator) read_actuator(*actuator, spec);
    // CAN ids are how frames find their actuator: required and unique.
    if (id_node == nullptr) {
      diag.error(j.mark,
                 path + ": backend " + std::string(type) + " needs a can_id for every joint");
    } else if (id_ok) {
      for (std::size_t k = 0; k < s.mit.joints.size(); ++k) {
        if (s.mit.joints[k].can_id == spec.can_id) {
          diag.error(j.mark, path + ".can_id: " + std::to_string(spec.can_id) +
                                 " is already the id of " + s.mit.joints[k].name);
        }
      }
    }
    if (!has_actuator) {
      diag.error(j.mark, path + ": backend " + std::string(type) +
                             " needs the joint's 'actuator' (MIT variant and ranges)");
    } else if (actuator && diag.ok()) {
      check_ranges(diag, j, spec, path);
    }
    s.mit.joints.push_back(std::move(spec));
  }
  config::Mark reply_timeout_mark{1, 1};
  if (MapReader* b = setup.backend()) {
    b->integer("silent_cycles", s.mit.silent_cycles, 1, 1000);
    double timeout_s = 0.002;
    if (const Node* v = b->number_above("reply_timeout_s", timeout_s, 0.0, 1.0)) {
      reply_timeout_mark = v->mark;
    }
    s.mit.reply_timeout_ns = static_cast<std::int64_t>(std::llround(timeout_s * 1e9));
    b->number("bitrate_bit_s", s.mit.bitrate_bit_s, 1e4, 1e6);
    b->string("record_candump", s.record_candump);
  }
  if (diag.ok()) check_supervision(diag, cfg, s.mit, reply_timeout_mark);
  return s;
}

}  // namespace sketchbot::hal::mit
