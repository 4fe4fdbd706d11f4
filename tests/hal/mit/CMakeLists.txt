# The MIT actuators: the codec byte for byte, the simulator, the backend and its settings.
sketchbot_test(
  NAME hal_mit
  SOURCES mit_codec_test.cpp actuator_sim_test.cpp mit_backend_test.cpp mit_settings_test.cpp
  DEPS sketchbot::hal_backends sketchbot::hal_mit_sim sketchbot_test_alloc)
