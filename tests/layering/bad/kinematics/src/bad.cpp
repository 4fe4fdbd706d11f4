// A fixture for the CTest layering_catches_violations: a model that knows its parser. Never
// compiled.
#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/kinematics/arm_model.hpp"
