# The `socketcan` backend: MIT-protocol actuators on one CAN transport.
sketchbot_library(NAME hal_socketcan SOURCES src/mit_backend.cpp src/socketcan_backend.cpp
                  DEPS sketchbot::hal_can)
