# The whole set-up and the backend factory: the one place of the HAL that knows every backend,
# in two libraries. hal_setup reads a set-up with every backend's settings reader (their option
# types, none of their I/O): what the offline tools link. hal_backends builds the backend it
# names (and the CiA 402 arm: the protocol on its transport, with the simulated drives of
# loopback): what the robot-side programs link.
sketchbot_library(
  NAME hal_setup
  SOURCES src/setup.cpp
  DEPS sketchbot::config sketchbot::hal sketchbot::hal_loopback_settings
       sketchbot::hal_socketcan_settings sketchbot::hal_mock_settings sketchbot::hal_nao_settings
       sketchbot::hal_canopen_settings sketchbot::hal_canopen_sim_settings
       sketchbot::hal_mit_settings sketchbot::hal_mit_sim_settings
  HEADERS_OF hal_loopback hal_socketcan hal_mock hal_nao hal_nao_sim hal_canopen hal_canopen_sim
             hal_mit hal_mit_sim hal_can)
sketchbot_library(
  NAME hal_backends
  SOURCES src/factory.cpp src/cia402_arm.cpp
  DEPS sketchbot::hal_setup sketchbot::hal_loopback sketchbot::hal_socketcan sketchbot::hal_mock
       sketchbot::hal_nao sketchbot::hal_nao_sim sketchbot::hal_canopen sketchbot::hal_canopen_sim)
