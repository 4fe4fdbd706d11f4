sketchbot_library(
  NAME rt
  SOURCES src/sketchd_cli.cpp src/plan.cpp src/timed_path.cpp src/preflight.cpp src/pid.cpp src/timing.cpp src/realtime.cpp src/controller.cpp src/loop.cpp src/log_writer.cpp
  DEPS sketchbot::config sketchbot::kinematics sketchbot::hal_backends
  PRIVATE_DEPS sketchbot_toolsupport)
target_compile_definitions(sketchbot_rt PRIVATE SKETCHBOT_VERSION="${PROJECT_VERSION}")
