# CAN: candump lines, bus load, the in-process bus and the rig.
sketchbot_test(NAME hal_can
               SOURCES candump_test.cpp bus_load_test.cpp inprocess_bus_test.cpp rig_test.cpp
               DEPS sketchbot::hal_can sketchbot::hal_mit)
