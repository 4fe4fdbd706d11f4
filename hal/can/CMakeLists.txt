# CAN: frames, the MIT actuator codec, candump logs, bus load, and the transports.
find_package(Threads REQUIRED)
sketchbot_library(
  NAME hal_can
  SOURCES src/frame.cpp src/candump.cpp src/bus_load.cpp src/inprocess_bus.cpp
          src/socketcan_transport.cpp src/recorder.cpp src/rig.cpp
  DEPS sketchbot::hal Threads::Threads)
