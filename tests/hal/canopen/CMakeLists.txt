# CANopen CiA 402: the codec byte for byte, the simulated drives, the backend and its settings.
sketchbot_test(NAME hal_canopen
               SOURCES canopen_codec_test.cpp drive_sim_test.cpp cia402_backend_test.cpp
                       cia402_settings_test.cpp
               DEPS sketchbot::hal_backends sketchbot_test_alloc)
