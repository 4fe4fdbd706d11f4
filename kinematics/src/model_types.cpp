#include "sketchbot/kinematics/model_types.hpp"

namespace sketchbot::kinematics {
namespace {

constexpr std::array<std::string_view, 5> kRoles = {"shoulder pitch", "shoulder roll", "elbow yaw",
                                                    "elbow roll", "wrist yaw"};
// The configured form's chain index of each entry.
constexpr std::array<std::size_t, 3> kThreeJointChain = {0, 1, 3};

}  // namespace

std::string_view chain_role(std::size_t chain_index) noexcept {
  return chain_index < kRoles.size() ? kRoles[chain_index] : "?";
}

std::vector<JointIssue> check_joint_roles(ArmKind kind, std::string_view kind_name,
                                          std::span<const ConfiguredJoint> joints) {
  std::vector<JointIssue> issues;
  const bool reduced = kind != ArmKind::full_5dof;
  const bool three = reduced && joints.size() == 3;
  if (joints.size() != 5 && !three) {
    issues.push_back(
        {-1,
         "the NAO right-arm models need five joints in chain order (shoulder pitch, "
         "shoulder roll, elbow yaw, elbow roll, wrist yaw)" +
             std::string(reduced ? " or, for the reduced models, only the three driven "
                                   "ones (shoulder pitch, shoulder roll, elbow roll)"
                                 : "") +
             ", got " + std::to_string(joints.size())});
    return issues;
  }
  for (std::size_t i = 0; i < joints.size(); ++i) {
    const std::size_t chain = three ? kThreeJointChain[i] : i;
    const bool held = chain == 2 || chain == 4;
    const ConfiguredJoint& j = joints[i];
    const int at = static_cast<int>(i);
    const std::string who = std::string(j.name) + " (the " + std::string(kRoles[chain]) + ")";
    if (held && !j.hold_rad) {
      issues.push_back(
          {at, who + " is not driven by model " + std::string(kind_name) + "; give its hold_rad"});
    } else if (!held && j.hold_rad) {
      issues.push_back({at, who + " is driven by model " + std::string(kind_name) +
                                "; it cannot have a hold_rad"});
    } else if (chain == 2 && *j.hold_rad != 0.0) {
      issues.push_back({at,
                        ".hold_rad: the reduced model is exact only with the elbow yaw held "
                        "at 0 (its axes are parallel only there)"});
    }
  }
  return issues;
}

JointLayout joint_layout(std::size_t count) noexcept {
  JointLayout l;
  if (count == 3) {
    for (std::size_t i = 0; i < 3; ++i) l.chain[kThreeJointChain[i]] = static_cast<int>(i);
  } else {
    for (std::size_t i = 0; i < 5 && i < count; ++i) l.chain[i] = static_cast<int>(i);
  }
  for (std::size_t d = 0; d < 3; ++d) l.driven[d] = l.chain[kThreeJointChain[d]];
  return l;
}

}  // namespace sketchbot::kinematics
