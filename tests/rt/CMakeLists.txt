# The controller, its supervisor, the loop and its timing, the session, the run's stats.
sketchbot_test(
  NAME rt
  SOURCES pid_test.cpp controller_test.cpp button_test.cpp timing_test.cpp loop_test.cpp loop_alloc_test.cpp
          session_test.cpp run_stats_test.cpp
  DEPS sketchbot::rt sketchbot::hal_backends sketchbot_test_alloc)
