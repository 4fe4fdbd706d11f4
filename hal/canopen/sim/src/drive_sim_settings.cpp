#include "sketchbot/hal/canopen/sim/drive_sim_settings.hpp"

#include <algorithm>
#include <cmath>

namespace sketchbot::hal::canopen::sim {
namespace {

using config::MapReader;
using config::Need;
using config::Node;
using config::Reader;

constexpr config::Choice<FaultKind> kKinds[] = {
    {"emcy", FaultKind::emcy},
    {"blocked", FaultKind::blocked},
    {"silent", FaultKind::silent},
    {"no_sdo_reply", FaultKind::no_sdo_reply},
    {"late_boot", FaultKind::late_boot},
    {"boot_in_fault", FaultKind::boot_in_fault},
    {"fault_persists", FaultKind::fault_persists},
};

}  // namespace

std::vector<DriveSpec> drive_specs(const config::RobotConfig& cfg, const Cia402Options& drives,
                                   const std::vector<std::optional<mit::sim::SimBlock>>& blocks) {
  std::vector<DriveSpec> out;
  for (std::size_t i = 0; i < drives.joints.size() && i < blocks.size(); ++i) {
    if (!blocks[i]) return {};
    const Cia402JointSpec& j = drives.joints[i];
    const mit::sim::SimBlock& b = *blocks[i];
    DriveSpec d;
    d.name = j.name;
    d.node = j.node;
    d.plant = b.params;
    const config::JointConfig& jc = cfg.joints[i];
    const double q0 =
        b.initial_rad.value_or(std::clamp(jc.hold_rad.value_or(0.0), jc.min_rad, jc.max_rad));
    d.initial_rad = j.direction * j.gear_ratio * q0 + j.offset_rad;
    d.counts_per_rad = j.counts_per_rad;
    d.velocity_units_per_rad_s = j.velocity_units_per_rad_s;
    d.rated_torque_nm = b.params.torque_limit_nm;
    const double w = kServoBandwidth_rad_s;
    d.servo_kp = b.params.inertia_kg_m2 * w * w;
    d.servo_kd = 2 * b.params.inertia_kg_m2 * w;
    d.quick_stop_kd = 2 * d.servo_kd;
    out.push_back(std::move(d));
  }
  return out;
}

std::vector<Fault> read_drive_faults(config::SetupReader& setup) {
  std::vector<Fault> out;
  const config::RobotConfig& cfg = setup.config();
  Reader& r = setup.reader();
  config::for_each_backend_item(
      setup, "sim_faults", [&](MapReader& m, const Node& item, const std::string& path) {
        Fault f;
        m.choice<FaultKind>("kind", f.kind, kKinds, Need::required);
        std::string joint;
        m.string("joint", joint, Need::required);
        m.integer("after_frames", f.active.from, 0, 1'000'000'000);
        m.integer("code", f.code, 0, 0xFFFF);
        double delay_s = 0;
        m.number("delay_s", delay_s, 0.0, 60.0);
        f.delay_ns = static_cast<std::int64_t>(std::llround(delay_s * 1e9));
        m.finish();
        f.drive = config::joint_index(cfg, joint);
        if (f.drive < 0 && !joint.empty()) {
          r.diag().error(item.mark, path + ".joint: no joint named '" + joint + "'");
        }
        out.push_back(f);
      });
  return out;
}

}  // namespace sketchbot::hal::canopen::sim
