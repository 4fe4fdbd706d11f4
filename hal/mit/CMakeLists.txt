# The MIT-protocol backend: N actuators on any CAN transport.
# Its settings reader apart: the offline tools read a set-up without the backend's I/O.
sketchbot_library(NAME hal_mit_settings SOURCES src/mit_settings.cpp
                  DEPS sketchbot::config sketchbot::hal HEADERS_OF hal_mit hal_can)
sketchbot_library(NAME hal_mit SOURCES src/mit_codec.cpp src/mit_backend.cpp
                  DEPS sketchbot::hal_can sketchbot::config sketchbot::hal_mit_settings)
add_subdirectory(sim)
