#include "sketchbot/hal/mock/mock_settings.hpp"

#include <algorithm>
#include <cmath>

namespace sketchbot::hal::mock {
namespace {

constexpr config::Choice<CommandInterface> kInterfaces[] = {
    {"effort", CommandInterface::effort},
    {"position", CommandInterface::position},
};
constexpr config::Choice<Pacing> kPacings[] = {
    {"loop", Pacing::sleep},
    {"hardware", Pacing::hardware},
};

}  // namespace

MockOptions mock_options(const config::RobotConfig& cfg) {
  MockOptions o;
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    const config::JointConfig& j = cfg.joints[i];
    o.joint_names.push_back(j.name);
    if (i < kMaxJoints) {
      o.initial_position_rad[i] = std::clamp(j.hold_rad.value_or(0.0), j.min_rad, j.max_rad);
    }
  }
  return o;
}

MockOptions read_mock_settings(config::SetupReader& setup) {
  MockOptions o = mock_options(setup.config());
  // The mock stands in for any arm: the keys other backends read in a joint's entry are
  // accepted and not used, so a set-up switches to the mock by its backend block alone.
  for (config::MapReader& j : setup.joints()) {
    for (std::string_view key :
         {"can_id", "can_reply_id", "direction", "offset_rad", "gear_ratio", "actuator", "sim"}) {
      static_cast<void>(j.optional(key));
    }
  }
  config::MapReader* b = setup.backend();
  if (b == nullptr) return o;
  auto m = b->optional_map("mock");
  if (!m) return o;
  m->choice<CommandInterface>("command_interface", o.interface, kInterfaces);
  Pacing pacing = Pacing::sleep;
  m->choice<Pacing>("pacing", pacing, kPacings);
  o.hardware_pacing = pacing == Pacing::hardware;
  auto seconds = [&](std::string_view key, std::int64_t& out_ns, double lo, double hi) {
    double s = static_cast<double>(out_ns) * 1e-9;
    if (m->number(key, s, lo, hi)) out_ns = static_cast<std::int64_t>(std::llround(s * 1e9));
  };
  seconds("tick_s", o.tick_ns, 1e-4, 1.0);
  seconds("tick_jitter_s", o.tick_jitter_ns, 0.0, 0.1);
  seconds("write_delay_s", o.write_delay_ns, 0.0, 1.0);
  constexpr std::int64_t kMaxCycle = 100'000'000;
  m->integer("delay_from_cycle", o.delay_window.from, 0, kMaxCycle);
  m->integer("delay_cycles", o.delay_window.count, 0, kMaxCycle);
  m->integer("drop_from_cycle", o.drop_window.from, -1, kMaxCycle);
  m->integer("drop_cycles", o.drop_window.count, 1, kMaxCycle);
  m->integer("drop_every", o.drop_every, 0, kMaxCycle);
  m->integer("read_fault_at_cycle", o.read_fault_at_cycle, -1, kMaxCycle);
  m->integer("write_fault_at_cycle", o.write_fault_at_cycle, -1, kMaxCycle);
  m->boolean("fail_activate", o.fail_activate);
  m->boolean("fail_deactivate", o.fail_deactivate);
  if (o.tick_jitter_ns >= o.tick_ns / 2) {
    setup.diag().error(m->key_mark("tick_jitter_s"),
                       m->path("tick_jitter_s") + ": must be less than half of tick_s");
  }
  m->finish();
  return o;
}

}  // namespace sketchbot::hal::mock
