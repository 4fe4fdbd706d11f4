#include "sketchbot/config/robot_config.hpp"

#include <cstdio>

namespace sketchbot::config {

std::string_view to_string(ArmModel m) {
  switch (m) {
    case ArmModel::nao_right_arm_reduced:
      return "nao_right_arm_reduced";
    case ArmModel::nao_right_arm_reduced_paper:
      return "nao_right_arm_reduced_paper";
    case ArmModel::nao_right_arm_5dof:
      return "nao_right_arm_5dof";
  }
  return "?";
}

std::string_view to_string(CalibrationMethod m) {
  switch (m) {
    case CalibrationMethod::four_point:
      return "four-point";
    case CalibrationMethod::lsq:
      return "lsq";
    case CalibrationMethod::rigid:
      return "rigid";
  }
  return "?";
}

std::string_view to_string(ClockMode m) {
  switch (m) {
    case ClockMode::real:
      return "real";
    case ClockMode::virtual_clock:
      return "virtual";
    case ClockMode::backend:
      return "backend";
  }
  return "?";
}

std::string_view to_string(PermissionPolicy p) {
  return p == PermissionPolicy::warn ? "warn" : "refuse";
}

std::string_view to_string(BackendType t) {
  switch (t) {
    case BackendType::loopback:
      return "loopback";
    case BackendType::socketcan:
      return "socketcan";
    case BackendType::nao:
      return "nao";
    case BackendType::mock:
      return "mock";
  }
  return "?";
}

std::string_view to_string(NaoInterface i) {
  return i == NaoInterface::dcm ? "dcm" : "lola";
}

std::string_view to_string(MitVariant v) {
  switch (v) {
    case MitVariant::katz:
      return "katz";
    case MitVariant::cubemars:
      return "cubemars";
    case MitVariant::damiao:
      return "damiao";
  }
  return "?";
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

std::string summary(const RobotConfig& cfg) {
  std::string backend(to_string(cfg.backend.type));
  switch (cfg.backend.type) {
    case BackendType::loopback:
      backend += " (" + cfg.backend.loopback_bus + ")";
      break;
    case BackendType::socketcan:
      backend += " (" + cfg.backend.socketcan_interface + ")";
      break;
    case BackendType::nao:
      backend += " (" + std::string(to_string(cfg.backend.nao_interface)) + ")";
      break;
    case BackendType::mock:
      backend += cfg.backend.mock.hardware_pacing ? " (hardware-paced)" : " (ideal)";
      break;
  }
  char buf[512];
  const std::size_t driven = cfg.driven_joint_count();
  std::snprintf(buf, sizeof buf,
                "%s: %s, arm %.*s, %zu joints (%zu driven, %zu held), backend %s, loop %.0f Hz "
                "(%.*s clock), table %.0f x %.0f mm, calibration %s",
                cfg.source_file.c_str(), cfg.name.empty() ? "(unnamed)" : cfg.name.c_str(),
                static_cast<int>(to_string(cfg.arm.model).size()), to_string(cfg.arm.model).data(),
                cfg.joints.size(), driven, cfg.joints.size() - driven, backend.c_str(),
                1.0 / cfg.loop.period_s, static_cast<int>(to_string(cfg.loop.clock).size()),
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
