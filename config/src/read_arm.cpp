// The arm and joints sections, and the model's rules on the joint list.
#include <cmath>
#include <numbers>

#include "sections.hpp"

namespace sketchbot::config::sections {
namespace {

constexpr Choice<kinematics::ArmKind> kArmModels[] = {
    {"nao_right_arm_reduced", kinematics::ArmKind::reduced},
    {"nao_right_arm_reduced_paper", kinematics::ArmKind::reduced_paper},
    {"nao_right_arm_5dof", kinematics::ArmKind::full_5dof},
};
constexpr double kMaxAngle_rad = 4 * std::numbers::pi;

void read_pid(MapReader& m, PidGains& pid) {
  read_numbers<PidGains>(
      m, pid,
      {
          {"kp", &PidGains::kp, 0.0, 1e300, false, Need::required},
          {"ki", &PidGains::ki, 0.0, 1e300, false, Need::required},
          {"kd", &PidGains::kd, 0.0, 1e300, false, Need::required},
          {"integral_limit", &PidGains::integral_limit, 0.0, 1e300, false, Need::required},
          // No "0 = unlimited": every joint's PID output is clamped, so the
          // actuator's torque check (and the robot) always has a bound.
          {"output_limit", &PidGains::output_limit, 0.0, 1e6, true, Need::required},
          {"derivative_cutoff_hz", &PidGains::derivative_cutoff_hz, 0.0, 1e300},
      });
  m.finish();
}

void read_limits(Reader& r, MapReader& m, JointConfig& j) {
  const Node* v = m.required("limits_rad");
  if (v == nullptr) return;
  auto lim = r.numbers<2>(*v, m.path("limits_rad"));
  if (!lim) return;
  if ((*lim)[0] >= (*lim)[1]) {
    r.error(*v, m.path("limits_rad"), "the lower limit must be below the upper limit");
  } else if (std::abs((*lim)[0]) > kMaxAngle_rad || std::abs((*lim)[1]) > kMaxAngle_rad) {
    r.error(*v, m.path("limits_rad"), "limits beyond ±4π rad are not joint limits");
  } else {
    j.min_rad = (*lim)[0];
    j.max_rad = (*lim)[1];
  }
}

}  // namespace

std::string_view arm_model_name(kinematics::ArmKind m) {
  return name_of<kinematics::ArmKind>(kArmModels, m);
}

void read_arm(MapReader& m, ArmConfig& arm) {
  m.choice<kinematics::ArmKind>("model", arm.model, kArmModels, Need::required);
  if (auto g = m.required_map("geometry_m")) {
    using G = kinematics::NaoArmGeometry;
    auto len = [](std::string_view key, double G::*member) {
      return NumberField<G>{key, member, 0.0, kMaxLength_m, true, Need::required};
    };
    read_numbers<G>(*g, arm.geometry,
                    {len("shoulder_offset_y", &G::shoulder_offset_y_m),
                     len("shoulder_offset_z", &G::shoulder_offset_z_m),
                     len("upper_arm_length", &G::upper_arm_length_m),
                     len("elbow_offset_y", &G::elbow_offset_y_m),
                     len("lower_arm_length", &G::lower_arm_length_m),
                     len("hand_offset_x", &G::hand_offset_x_m)});
    g->finish();
  }
  m.finish();
}

void read_joints(Reader& r, const Node& list, Mark list_mark, RobotConfig& cfg,
                 std::vector<MapReader>& readers) {
  if (!r.list(list, "joints")) return;
  if (list.items.empty() || list.items.size() > kMaxJoints) {
    r.diag().error(list_mark, "joints: expected 1 to " + std::to_string(kMaxJoints) +
                                  " joints, got " + std::to_string(list.items.size()));
    return;
  }
  for (std::size_t i = 0; i < list.items.size(); ++i) {
    const Node& item = *list.items[i];
    MapReader m(r, item, Reader::item_path("joints", i), item.mark);
    if (!m.valid()) continue;
    JointConfig j;
    j.mark = item.mark;
    m.string("name", j.name, Need::required);
    read_limits(r, m, j);
    // A lower bound too: speeds near 0 make paths (and the samples that check them) endless.
    m.number("max_speed_rad_s", j.max_speed_rad_s, 0.01, 1000.0, Need::required);
    m.number_above("max_accel_rad_s2", j.max_accel_rad_s2, 0.0, 1e5);
    if (auto pid = m.required_map("pid")) read_pid(*pid, j.pid);
    if (const Node* v = m.optional("hold_rad")) {
      if (auto h = r.number(*v, m.path("hold_rad"))) {
        const bool limits_known = j.min_rad < j.max_rad;  // else already reported
        if (limits_known && (*h < j.min_rad || *h > j.max_rad)) {
          r.error(*v, m.path("hold_rad"), "the held angle lies outside the joint's limits");
        } else {
          j.hold_rad = *h;
        }
      }
    }
    if (auto imp = m.optional_map("impedance")) {
      imp->number("kp", j.impedance_kp, 0.0, 1e5, Need::required);
      imp->number("kd", j.impedance_kd, 0.0, 1e4, Need::required);
      imp->finish();
    }
    m.number("stiffness", j.stiffness, 0.0, 1.0);
    if (auto mod = m.optional_map("model")) {
      JointConfig::Model& o = j.model;
      mod->number("inertia_kg_m2", o.inertia_kg_m2, 0.0, 100.0);
      mod->number("viscous_nm_s_rad", o.viscous_nm_s_rad, 0.0, 1e3);
      mod->number("coulomb_nm", o.coulomb_nm, 0.0, 1e3);
      mod->number("gravity_nm", o.gravity_nm, -1e3, 1e3);
      mod->number("gravity_zero_rad", o.gravity_zero_rad, -7.0, 7.0);
      mod->finish();
    }
    cfg.joints.push_back(std::move(j));
    readers.push_back(std::move(m));
  }
}

void check_joint_roles(Reader& r, const RobotConfig& cfg) {
  std::vector<kinematics::ConfiguredJoint> joints;
  for (const JointConfig& j : cfg.joints) joints.push_back({j.name, j.hold_rad});
  for (const auto& issue :
       kinematics::check_joint_roles(cfg.arm.model, arm_model_name(cfg.arm.model), joints)) {
    if (issue.joint < 0) {
      r.diag().error(cfg.joints.front().mark, "joints: " + issue.message);
      continue;
    }
    const auto i = static_cast<std::size_t>(issue.joint);
    const std::string path = Reader::item_path("joints", i);
    r.diag().error(cfg.joints[i].mark,
                   path + (issue.message.starts_with(".") ? "" : ": ") + issue.message);
  }
}

}  // namespace sketchbot::config::sections
