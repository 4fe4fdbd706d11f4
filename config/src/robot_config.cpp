#include "sketchbot/config/robot_config.hpp"

#include <cstdio>

#include "sections.hpp"

namespace sketchbot::config {

std::string_view to_string(kinematics::ArmKind m) {
  return sections::arm_model_name(m);
}

std::string_view to_string(kinematics::CalibrationMethod m) {
  return sections::calibration_method_name(m);
}

std::string_view to_string(ClockMode m) {
  return sections::clock_name(m);
}

std::string_view to_string(PermissionPolicy p) {
  return sections::policy_name(p);
}

const JointConfig* RobotConfig::joint(std::string_view joint_name) const {
  for (const auto& j : joints) {
    if (j.name == joint_name) return &j;
  }
  return nullptr;
}

std::size_t RobotConfig::driven_joint_count() const {
  std::size_t n = 0;
  for (const auto& j : joints) n += j.hold_rad ? 0 : 1;
  return n;
}

std::string summary(const RobotConfig& cfg, std::string_view backend) {
  char buf[512];
  const std::size_t driven = cfg.driven_joint_count();
  std::snprintf(buf, sizeof buf,
                "%s: %s, arm %.*s, %zu joints (%zu driven, %zu held), backend %.*s, loop %.0f Hz "
                "(%.*s clock), table %.0f x %.0f mm, calibration %s",
                cfg.source_file.c_str(), cfg.name.empty() ? "(unnamed)" : cfg.name.c_str(),
                static_cast<int>(to_string(cfg.arm.model).size()), to_string(cfg.arm.model).data(),
                cfg.joints.size(), driven, cfg.joints.size() - driven,
                static_cast<int>(backend.size()), backend.data(), 1.0 / cfg.loop.period_s,
                static_cast<int>(to_string(cfg.loop.clock).size()),
                to_string(cfg.loop.clock).data(), (cfg.table.x_max_m - cfg.table.x_min_m) * 1e3,
                (cfg.table.y_max_m - cfg.table.y_min_m) * 1e3,
                cfg.calibration.table_to_robot
                    ? "transform"
                    : (std::to_string(cfg.calibration.point_pairs.size()) + " point pairs (" +
                       std::string(to_string(cfg.calibration.method)) + ")")
                          .c_str());
  return buf;
}

}  // namespace sketchbot::config
