#include "sketchbot/hal/loopback/loopback_settings.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>

#include "sketchbot/core/hand_guide.hpp"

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
    // A hand-guide script moves the simulated joints as if a person pushed the arm.
    if (auto h = b->optional_map("hand_guide")) {
      std::string file;
      double noise = 0;
      const config::Node* f = h->string("file", file, config::Need::required);
      h->number("noise_rad", noise, 0.0, 0.1);
      h->finish();
      if (f != nullptr) {
        // Relative to the set-up file's folder.
        const std::filesystem::path base =
            std::filesystem::path(setup.config().source_file).parent_path();
        if (std::filesystem::path(file).is_relative() && !base.empty())
          file = (base / file).string();
        auto g = core::load_hand_guide(file);
        if (!g) {
          setup.reader().error(*f, h->path("file"), g.error());
        } else {
          // Every joint the script names must be one of the arm's: a misspelt name would
          // leave that joint unmoved without a word.
          for (const std::string& name : g->joints) {
            const bool known =
                std::any_of(o.sim_joints.begin(), o.sim_joints.end(),
                            [&](const mit::sim::SimJoint& s) { return s.name == name; });
            if (!known) {
              setup.reader().error(*f, h->path("file"),
                                   file + ":1: '" + name + "' is not a joint of this set-up");
            }
          }
          for (std::size_t i = 0; i < o.sim_joints.size(); ++i) {
            mit::sim::SimJoint& s = o.sim_joints[i];
            const core::GuideTrack* tr = g->track(s.name);
            if (tr == nullptr) continue;
            const mit::MitJointSpec& m = can.mit.joints[i];
            s.guide = *tr;
            for (double& q : s.guide.q_rad) q = m.direction * m.gear_ratio * q + m.offset_rad;
            s.guide_noise_rad = std::abs(m.gear_ratio) * noise;
          }
        }
      }
    }
  }
  o.mit = std::move(can.mit);
  o.record_candump = std::move(can.record_candump);
  return o;
}

}  // namespace sketchbot::hal::loopback
