# The hardware abstraction layer: the Backend interface and clocks here, then one folder per
# part: can/ (transports, codec, logs), sim/ (simulated actuators), and one per backend.
sketchbot_library(NAME hal SOURCES src/backend.cpp src/clock.cpp)
add_subdirectory(can)
add_subdirectory(sim)
add_subdirectory(socketcan)
