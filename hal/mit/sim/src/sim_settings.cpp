#include "sketchbot/hal/mit/sim/sim_settings.hpp"

#include <cmath>
#include <numbers>

namespace sketchbot::hal::mit::sim {
namespace {

using config::MapReader;
using config::Need;
using config::Node;
using config::NumberField;
using config::Reader;

constexpr double kMaxAngle_rad = 4 * std::numbers::pi;

constexpr config::Choice<FaultKind> kFaultKinds[] = {
    {"silent", FaultKind::silent},   {"stuck_encoder", FaultKind::stuck_encoder},
    {"garbage", FaultKind::garbage}, {"nan", FaultKind::nan},
    {"late", FaultKind::late},       {"wrong_id", FaultKind::wrong_id},
    {"bus_off", FaultKind::bus_off}, {"encoder_offset", FaultKind::encoder_offset},
};

SimBlock read_block(MapReader& m) {
  SimBlock s;
  s.params.coulomb_nm = 0;  // the keys not given are 0, not the model's defaults
  s.params.gravity_nm = 0;
  using P = ActuatorParams;
  config::read_numbers<P>(
      m, s.params,
      {
          {"inertia_kg_m2", &P::inertia_kg_m2, 0.0, 1e3, true, Need::required},
          {"viscous_nm_s_rad", &P::viscous_nm_s_rad, 0.0, 1e4, false, Need::required},
          {"coulomb_nm", &P::coulomb_nm, 0.0, 1e4},
          {"torque_limit_nm", &P::torque_limit_nm, 0.0, 1e4, true, Need::required},
          {"gravity_nm", &P::gravity_nm, 0.0, 1e4},
          {"gravity_zero_rad", &P::gravity_zero_rad, -kMaxAngle_rad, kMaxAngle_rad},
      });
  m.integer("encoder_counts_per_rev", s.params.encoder_counts_per_rev, 0, 1 << 30);
  double initial = 0;
  if (m.number("initial_rad", initial, -kMaxAngle_rad, kMaxAngle_rad)) s.initial_rad = initial;
  m.finish();
  return s;
}

}  // namespace

std::vector<std::optional<SimBlock>> read_sim_blocks(config::SetupReader& setup) {
  std::vector<std::optional<SimBlock>> out;
  for (MapReader& j : setup.joints()) {
    auto m = j.optional_map("sim");
    out.push_back(m ? std::optional<SimBlock>(read_block(*m)) : std::nullopt);
  }
  return out;
}

std::vector<Fault> read_sim_faults(config::SetupReader& setup) {
  std::vector<Fault> out;
  const config::RobotConfig& cfg = setup.config();
  Reader& r = setup.reader();
  config::for_each_backend_item(
      setup, "sim_faults", [&](MapReader& m, const Node& item, const std::string& path) {
        Fault f;
        m.choice<FaultKind>("kind", f.kind, kFaultKinds, Need::required);
        std::string joint;
        m.string("joint", joint);
        m.integer("after_frames", f.active.from, 0, 1'000'000'000);
        double delay_s = 0;
        m.number("delay_s", delay_s, 0.0, 60.0);
        f.delay_ns = static_cast<std::int64_t>(std::llround(delay_s * 1e9));
        m.number("offset_rad", f.offset_rad, -10.0, 10.0);
        m.finish();
        f.joint = config::joint_index(cfg, joint);
        const bool bus = f.kind == FaultKind::bus_off;
        if (bus && !joint.empty()) {
          r.diag().error(item.mark, path + ".joint: bus_off affects the whole bus, not one joint");
        } else if (!bus && f.joint < 0) {
          r.diag().error(item.mark, path + ".joint: " +
                                        (joint.empty() ? std::string("this kind needs the joint")
                                                       : "no joint named '" + joint + "'"));
        }
        out.push_back(f);
      });
  return out;
}

}  // namespace sketchbot::hal::mit::sim
