// The loop, motion and safety sections.
#include "sections.hpp"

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

void read_safety(MapReader& m, SafetyConfig& c) {
  using S = SafetyConfig;
  read_numbers<S>(m, c,
                  {
                      {"tracking_error_rad", &S::tracking_error_rad, 0.0, 10.0, true},
                      {"limit_margin_rad", &S::limit_margin_rad, 0.0, 1.0},
                      {"stop_lift_s", &S::stop_lift_s, 0.0, 60.0},
                      {"stop_hold_s", &S::stop_hold_s, 0.0, 60.0},
                  });
  if (const Node* v = m.integer("feedback_timeout_cycles", c.feedback_timeout_cycles, 1, 100000)) {
    c.feedback_timeout_mark = v->mark;
  }
  m.finish();
}

}  // namespace sketchbot::config::sections
