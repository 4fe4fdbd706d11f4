# The hardware abstraction layer: the Backend interface and clocks here, then one folder per
# part: can/ (transports, codec, logs), sim/ (simulated actuators), and one per backend.
sketchbot_library(NAME hal SOURCES src/backend.cpp src/clock.cpp)
add_subdirectory(can)
add_subdirectory(sim)
add_subdirectory(socketcan)
add_subdirectory(loopback)

# The factory: the backend a robot set-up (config/) names.
sketchbot_library(NAME hal_backends SOURCES src/make_backend.cpp
                  DEPS sketchbot::config sketchbot::hal_loopback sketchbot::hal_socketcan)
