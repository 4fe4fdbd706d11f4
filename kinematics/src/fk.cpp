#include "sketchbot/kinematics/fk.hpp"

#include <cmath>

namespace sketchbot::kinematics {

Vec3 fk_full(const ArmModel& m, const NaoJoints& q) noexcept {
  return m.full.tool_position(q);
}

Vec3 fk_reduced(const ArmModel& m, const DrivenJoints& q) noexcept {
  // Table 2 (modified DH) multiplied out; base Trans(shoulder)·Rx(+90°) maps the chain's
  // (Px, Py, Pz) to torso (Px, -Pz, Py) + shoulder.
  const double t1 = -q[0];
  const double t2 = q[1] + m.delta_rad;
  const double t23 = t2 + q[2] - m.delta_rad + m.gamma_rad;
  const double k = m.l1_m * std::cos(t2) + m.l2_m * std::cos(t23);
  const double h = m.l1_m * std::sin(t2) + m.l2_m * std::sin(t23);
  return Vec3(k * std::cos(t1), m.shoulder_m.y() + h, m.shoulder_m.z() + k * std::sin(t1));
}

Vec3 fk(const ArmModel& m, const DrivenJoints& q) noexcept {
  if (m.kind == ArmKind::full_5dof) return fk_full(m, m.expand(q));
  return fk_reduced(m, q);
}

}  // namespace sketchbot::kinematics
