# The `socketcan` backend: the MIT backend on a SocketCAN socket.
sketchbot_library(NAME hal_socketcan SOURCES src/socketcan_backend.cpp src/socketcan_settings.cpp DEPS sketchbot::hal_mit)
