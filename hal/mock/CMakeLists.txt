# The `mock` backend: ideal actuators with scheduled delays, dropped replies and faults.
sketchbot_library(NAME hal_mock SOURCES src/mock_backend.cpp src/mock_settings.cpp
                  DEPS sketchbot::hal sketchbot::config)
