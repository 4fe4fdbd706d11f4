# The `loopback` backend: the MIT backend against simulated actuators (in process or on vcan).
sketchbot_library(NAME hal_loopback SOURCES src/loopback_backend.cpp src/loopback_settings.cpp
                  DEPS sketchbot::hal_mit sketchbot::hal_mit_sim)
