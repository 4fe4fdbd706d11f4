# rt/motion: plans, geometry, the timed path, preflight, the log format (no HAL).
add_subdirectory(motion)
# The online layer: controller, supervisor, PID, the loop, its timing and real-time settings,
# the log writer and the start-up/shutdown sequence. Links the HAL interface only: the
# programs choose the backends.
find_package(Threads REQUIRED)
sketchbot_library(
  NAME rt
  SOURCES src/pid.cpp src/timing.cpp src/thread_settings.cpp src/supervisor.cpp src/controller.cpp src/controller_cycle.cpp src/controller_probe.cpp
          src/loop.cpp
          src/log_writer.cpp src/session.cpp src/run_stats.cpp
  DEPS sketchbot::motion sketchbot::hal Threads::Threads)
