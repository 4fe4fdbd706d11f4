# The motion library, used offline (sketch-plan's estimate, sketch-render's log reader) and
# online (sketchd): stroke plans, the robot set-up's geometry, the timed path, the preflight
# and the log format. No HAL: it depends on config and kinematics only.
sketchbot_library(
  NAME motion
  SOURCES src/plan.cpp src/geometry.cpp src/timed_path.cpp src/timed_path_speed.cpp src/preflight.cpp src/log_format.cpp
  DEPS sketchbot::config sketchbot::kinematics)
