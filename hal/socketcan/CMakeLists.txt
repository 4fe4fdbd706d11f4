# The `socketcan` backend: the MIT backend on a SocketCAN socket.
sketchbot_library(NAME hal_socketcan_settings SOURCES src/socketcan_settings.cpp
                  DEPS sketchbot::hal_mit_settings HEADERS_OF hal_socketcan hal_mit hal_can)
sketchbot_library(NAME hal_socketcan SOURCES src/socketcan_backend.cpp
                  DEPS sketchbot::hal_mit sketchbot::hal_socketcan_settings)
