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
  MapReader* b = setup.backend();
  if (b == nullptr) return out;
  const Node* list = b->optional("sim_faults");
  if (list == nullptr) return out;
  Reader& r = setup.reader();
  const config::RobotConfig& cfg = setup.config();
  if (!r.list(*list, "backend.sim_faults")) return out;
  for (std::size_t i = 0; i < list->items.size(); ++i) {
    const Node& item = *list->items[i];
    const std::string path = Reader::item_path("backend.sim_faults", i);
    MapReader m(r, item, path, item.mark);
    if (!m.valid()) continue;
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
    for (std::size_t k = 0; k < cfg.joints.size(); ++k) {
      if (cfg.joints[k].name == joint) f.joint = static_cast<int>(k);
    }
    const bool bus = f.kind == FaultKind::bus_off;
    if (bus && !joint.empty()) {
      r.diag().error(item.mark, path + ".joint: bus_off affects the whole bus, not one joint");
    } else if (!bus && f.joint < 0) {
      r.diag().error(item.mark, path + ".joint: " +
                                    (joint.empty() ? std::string("this kind needs the joint")
                                                   : "no joint named '" + joint + "'"));
    }
    out.push_back(f);
  }
  return out;
}

}  // namespace sketchbot::hal::mit::sim
