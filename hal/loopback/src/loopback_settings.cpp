#include "sketchbot/hal/loopback/loopback_settings.hpp"

#include <algorithm>

#include "sketchbot/hal/mit/mit_settings.hpp"

namespace sketchbot::hal::loopback {

std::vector<mit::sim::SimJoint> sim_joints(
    const config::RobotConfig& cfg, const mit::MitBackendOptions& mit,
    const std::vector<std::optional<mit::sim::SimBlock>>& blocks) {
  std::vector<mit::sim::SimJoint> out;
  for (std::size_t i = 0; i < cfg.joints.size() && i < mit.joints.size() && i < blocks.size();
       ++i) {
    if (!blocks[i]) continue;
    const config::JointConfig& j = cfg.joints[i];
    const mit::MitJointSpec& m = mit.joints[i];
    mit::sim::SimJoint s;
    s.name = j.name;
    s.can_id = m.can_id;
    s.reply_id = m.reply_id;
    s.ranges = m.ranges;
    s.variant = m.variant;
    s.params = blocks[i]->params;
    const double q0 =
        blocks[i]->initial_rad.value_or(std::clamp(j.hold_rad.value_or(0.0), j.min_rad, j.max_rad));
    s.initial_position_rad = m.direction * m.gear_ratio * q0 + m.offset_rad;
    out.push_back(std::move(s));
  }
  return out;
}

LoopbackOptions read_loopback_settings(config::SetupReader& setup) {
  LoopbackOptions o;
  mit::MitArmSettings can = mit::read_mit_settings(setup, "loopback");
  const auto blocks = mit::sim::read_sim_blocks(setup);
  for (std::size_t i = 0; i < blocks.size(); ++i) {
    if (!blocks[i]) {
      setup.diag().error(setup.config().joints[i].mark,
                         config::Reader::item_path("joints", i) +
                             ": backend loopback simulates every joint; give its 'sim' block");
    }
  }
  o.sim_joints = sim_joints(setup.config(), can.mit, blocks);
  o.faults = mit::sim::read_sim_faults(setup);
  // At the actuator: each fault's offset through its joint's direction and gear.
  for (mit::sim::Fault& f : o.faults) {
    if (f.joint < 0 || static_cast<std::size_t>(f.joint) >= can.mit.joints.size()) continue;
    const mit::MitJointSpec& m = can.mit.joints[static_cast<std::size_t>(f.joint)];
    f.offset_rad = m.direction * m.gear_ratio * f.offset_rad;
  }
  if (config::MapReader* b = setup.backend()) {
    if (const config::Node* v = b->string("bus", o.bus)) {
      mit::check_ifname(setup.reader(), *v, b->path("bus"), o.bus);
    }
    b->number_above("sim_substep_s", o.sim_substep_s, 0.0, 0.01);
  }
  o.mit = std::move(can.mit);
  o.record_candump = std::move(can.record_candump);
  return o;
}

}  // namespace sketchbot::hal::loopback
