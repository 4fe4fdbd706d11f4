# The MIT-protocol backend: N actuators on any CAN transport.
sketchbot_library(NAME hal_mit SOURCES src/mit_codec.cpp src/mit_backend.cpp src/mit_settings.cpp
                  DEPS sketchbot::hal_can sketchbot::config)
add_subdirectory(sim)
