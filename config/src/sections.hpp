// The section readers of a set-up file (setup_reader.cpp runs them in order). Each reads one
// mapping into its struct, reporting into the Reader; none returns early on a bad value, so one
// pass finds every mistake.
#pragma once

#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/config/yaml_reader.hpp"

namespace sketchbot::config::sections {

inline constexpr double kMaxLength_m = 10.0;  // nothing we drive is bigger

void read_arm(MapReader& m, ArmConfig& arm);
/// The config's word for a model kind.
std::string_view arm_model_name(kinematics::ArmKind m);
/// The joints list: each entry's generic keys; `readers` gets each valid entry's open reader
/// (the backend reads its keys from it), parallel to cfg.joints.
void read_joints(Reader& r, const Node& list, Mark list_mark, RobotConfig& cfg,
                 std::vector<MapReader>& readers);
/// The model's rules on the joint list (kinematics::check_joint_roles), at the joints' marks.
void check_joint_roles(Reader& r, const RobotConfig& cfg);

void read_table(MapReader& m, TableConfig& t);
std::string_view calibration_method_name(kinematics::CalibrationMethod m);
void read_calibration(MapReader& m, CalibrationConfig& c);
void read_tool(MapReader& m, ToolConfig& t);

void read_loop(MapReader& m, LoopConfig& l);
std::string_view clock_name(ClockMode m);
std::string_view policy_name(PermissionPolicy p);
void read_motion(MapReader& m, MotionConfig& c);
void read_feedforward(MapReader& m, FeedforwardConfig& c);
/// The safety block; its rest_pose node (needs the joints: resolve_rest_pose) into `rest`.
void read_safety(MapReader& m, SafetyConfig& c, const Node*& rest, const Node*& via,
                 const Node*& change);
/// safety.rest_pose: {joint name: rad} for every joint of the set-up, within its limits.
void resolve_rest_pose(Reader& r, const Node& rest, const Node* via, RobotConfig& cfg);
/// safety.pen_change_pose: every joint's angle within its limits.
void resolve_pen_change_pose(Reader& r, const Node& pose, RobotConfig& cfg);

}  // namespace sketchbot::config::sections
