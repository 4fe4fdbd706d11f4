# Plans, the timed path and the execution log.
sketchbot_test(NAME motion SOURCES plan_test.cpp timed_path_test.cpp log_format_test.cpp
               DEPS sketchbot::motion sketchbot::hal_backends sketchbot_test_alloc)
