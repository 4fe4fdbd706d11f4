# The vocabulary types (hal/core): Result, the SPSC ring, windows.
sketchbot_test(NAME core SOURCES core_test.cpp DEPS sketchbot::core Threads::Threads)
