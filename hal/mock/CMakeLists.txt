# The `mock` backend: ideal actuators with scheduled delays, dropped replies and faults.
sketchbot_library(NAME hal_mock_settings SOURCES src/mock_settings.cpp
                  DEPS sketchbot::hal sketchbot::config HEADERS_OF hal_mock)
sketchbot_library(NAME hal_mock SOURCES src/mock_backend.cpp
                  DEPS sketchbot::hal sketchbot::config sketchbot::hal_mock_settings)
