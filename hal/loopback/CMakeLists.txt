# The `loopback` backend: the MIT backend against simulated actuators (in process or on vcan).
sketchbot_library(NAME hal_loopback_settings SOURCES src/loopback_settings.cpp
                  DEPS sketchbot::hal_mit_settings sketchbot::hal_mit_sim_settings
                  HEADERS_OF hal_loopback hal_mit_sim hal_mit hal_can)
sketchbot_library(NAME hal_loopback SOURCES src/loopback_backend.cpp
                  DEPS sketchbot::hal_mit sketchbot::hal_mit_sim sketchbot::hal_loopback_settings)
