# The `mock` backend: ideal actuators with scheduled delays, dropped replies and faults.
sketchbot_library(NAME hal_mock SOURCES src/mock_backend.cpp DEPS sketchbot::hal)
