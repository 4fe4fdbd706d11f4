// The loop, motion and safety sections.
#include "sections.hpp"

#include <cmath>

namespace sketchbot::config::sections {
namespace {

constexpr Choice<ClockMode> kClocks[] = {
    {"real", ClockMode::real},
    {"virtual", ClockMode::virtual_clock},
};
constexpr Choice<PermissionPolicy> kPolicies[] = {
    {"warn", PermissionPolicy::warn},
    {"refuse", PermissionPolicy::refuse},
};

}  // namespace

std::string_view clock_name(ClockMode m) {
  return name_of<ClockMode>(kClocks, m);
}
std::string_view policy_name(PermissionPolicy p) {
  return name_of<PermissionPolicy>(kPolicies, p);
}

void read_loop(MapReader& m, LoopConfig& l) {
  m.number("period_s", l.period_s, 1e-4, 1.0);
  m.integer("priority", l.priority, 0, 99);
  m.integer("cpu", l.cpu, -1, 1023);
  m.boolean("lock_memory", l.lock_memory);
  m.choice<PermissionPolicy>("on_permission_denied", l.on_permission_denied, kPolicies);
  if (const Node* v = m.optional("clock")) {
    l.clock_mark = v->mark;
    if (auto c = m.reader().choice<ClockMode>(*v, m.path("clock"), kClocks)) l.clock = *c;
  }
  if (auto o = m.optional_map("overrun")) {
    o->integer("fault_after", l.overrun.fault_after, 1, 1000000);
    if (const Node* v = o->optional("window_cycles")) {
      if (auto w = m.reader().integer_in(*v, o->path("window_cycles"), 1, 100000000)) {
        if (*w < l.overrun.fault_after) {
          m.reader().error(
              *v, o->path("window_cycles"),
              "must be at least fault_after (" + std::to_string(l.overrun.fault_after) + ")");
        } else {
          l.overrun.window_cycles = static_cast<int>(*w);
        }
      }
    }
    o->finish();
  }
  m.finish();
}

void read_motion(MapReader& m, MotionConfig& c) {
  // Closed ranges with a lower bound: a speed near 0 would make the path's duration (and
  // the number of samples the preflight checks) explode.
  using M = MotionConfig;
  read_numbers<M>(m, c,
                  {
                      {"draw_speed_m_s", &M::draw_speed_m_s, 1e-3, 10.0},
                      {"draw_accel_m_s2", &M::draw_accel_m_s2, 1e-2, 100.0},
                      {"travel_speed_m_s", &M::travel_speed_m_s, 1e-3, 10.0},
                      {"travel_accel_m_s2", &M::travel_accel_m_s2, 1e-2, 100.0},
                      {"corner_tolerance_m", &M::corner_tolerance_m, 1e-6, 1e-3},
                      {"short_hop_m", &M::short_hop_m, 0.0, 0.05},
                      {"short_hop_height_m", &M::short_hop_height_m, 5e-4, 0.05},
                      {"approach_speed_fraction", &M::approach_speed_fraction, 0.01, 1.0},
                  });
  m.finish();
}

void read_feedforward(MapReader& m, FeedforwardConfig& c) {
  using F = FeedforwardConfig;
  read_numbers<F>(m, c,
                  {
                      {"lead_s", &F::lead_s, 0.0, 0.2},
                      {"inertia", &F::inertia, 0.0, 2.0},
                      {"friction", &F::friction, 0.0, 2.0},
                      {"gravity", &F::gravity, 0.0, 2.0},
                      {"coulomb_blend_rad_s", &F::coulomb_blend_rad_s, 1e-4, 1.0},
                  });
  m.finish();
}

void read_safety(MapReader& m, SafetyConfig& c, const Node*& rest, const Node*& via,
                 const Node*& change) {
  using S = SafetyConfig;
  read_numbers<S>(m, c,
                  {
                      {"tracking_error_rad", &S::tracking_error_rad, 0.0, 10.0, true},
                      {"limit_margin_rad", &S::limit_margin_rad, 0.0, 1.0},
                      {"stop_lift_s", &S::stop_lift_s, 0.0, 60.0},
                      {"stop_hold_s", &S::stop_hold_s, 0.0, 60.0},
                      {"stiffness_ramp_down_s", &S::stiffness_ramp_down_s, 0.0, 30.0},
                      {"fault_hold_stiffness", &S::fault_hold_stiffness, 0.0, 1.0},
                  });
  rest = m.optional("rest_pose");
  via = m.optional("rest_via");
  change = m.optional("pen_change_pose");
  if (rest != nullptr) c.rest_pose_mark = rest->mark;
  if (const Node* v = m.integer("feedback_timeout_cycles", c.feedback_timeout_cycles, 1, 100000)) {
    c.feedback_timeout_mark = v->mark;
  }
  m.finish();
}

namespace {

// {joint: rad} of the set-up's joints, each within its limits, into q (config order; the
// joints it does not name keep their NaN). False on any error.
bool read_pose(Reader& r, const Node& n, const std::string& path, const RobotConfig& cfg,
               std::vector<double>& q) {
  if (n.kind != NodeKind::mapping) {
    r.error(n, path, "expected a mapping of the set-up's joint names to angles (rad)");
    return false;
  }
  q.assign(cfg.joints.size(), std::nan(""));
  bool good = true;
  for (const auto& [key, value] : n.entries) {
    const std::string kp = path + "." + key->text;
    const JointConfig* j = cfg.joint(key->text);
    if (j == nullptr) {
      r.error(*key, kp, "not a joint of this set-up");
      good = false;
      continue;
    }
    auto v = r.number(*value, kp);
    if (!v) {
      good = false;
      continue;
    }
    if (*v < j->min_rad || *v > j->max_rad) {
      r.error(*value, kp,
              "the angle lies outside the joint's limits [" + std::to_string(j->min_rad) + ", " +
                  std::to_string(j->max_rad) + "]");
      good = false;
      continue;
    }
    q[static_cast<std::size_t>(j - cfg.joints.data())] = *v;
  }
  return good;
}

// A pose naming every joint of the set-up (read_pose), or an error naming those it misses.
bool read_whole_pose(Reader& r, const Node& n, const std::string& path, const RobotConfig& cfg,
                     const char* what, std::vector<double>& q) {
  if (!read_pose(r, n, path, cfg, q)) return false;
  std::string missing;
  for (std::size_t i = 0; i < q.size(); ++i) {
    if (std::isnan(q[i])) missing += (missing.empty() ? "" : ", ") + cfg.joints[i].name;
  }
  if (missing.empty()) return true;
  r.error(n, path, std::string("every joint needs ") + what + "; missing: " + missing);
  return false;
}

}  // namespace

void resolve_rest_pose(Reader& r, const Node& rest, const Node* via, RobotConfig& cfg) {
  std::vector<double> q;
  if (!read_whole_pose(r, rest, "safety.rest_pose", cfg, "a rest angle", q)) return;
  if (via != nullptr) {
    if (via->kind != NodeKind::sequence || via->items.empty() || via->items.size() > 4) {
      r.error(*via, "safety.rest_via", "expected a list of 1 to 4 waypoints ({joint: rad, ...})");
      return;
    }
    for (std::size_t k = 0; k < via->items.size(); ++k) {
      std::vector<double> w;
      if (!read_pose(r, *via->items[k], Reader::item_path("safety.rest_via", k), cfg, w)) return;
      cfg.safety.rest_via_rad.push_back(std::move(w));
    }
  }
  cfg.safety.rest_pose_rad = std::move(q);
}

void resolve_pen_change_pose(Reader& r, const Node& pose, RobotConfig& cfg) {
  std::vector<double> q;
  if (read_whole_pose(r, pose, "safety.pen_change_pose", cfg, "an angle", q))
    cfg.safety.pen_change_pose_rad = std::move(q);
}

}  // namespace sketchbot::config::sections
