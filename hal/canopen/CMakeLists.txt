# CANopen: the CiA 301 frames (NMT, SYNC, heartbeat, EMCY, SDO), an SDO client, the CiA 402
# state machine, and the backend driving CiA 402 drives over any CAN transport.
sketchbot_library(NAME hal_canopen_settings SOURCES src/cia402_settings.cpp
                  DEPS sketchbot::config sketchbot::hal HEADERS_OF hal_canopen hal_can)
sketchbot_library(NAME hal_canopen
                  SOURCES src/canopen_codec.cpp src/cia402.cpp src/sdo_client.cpp
                          src/cia402_backend.cpp src/cia402_activate.cpp src/cia402_configure.cpp
                  DEPS sketchbot::hal_can sketchbot::config sketchbot::hal_canopen_settings)
add_subdirectory(sim)
