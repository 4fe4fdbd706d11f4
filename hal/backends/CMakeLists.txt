# The set-up reader and backend factory: the one place of the HAL that knows every backend,
# and the CiA 402 arm (the protocol on its transport, with the simulated drives of loopback).
sketchbot_library(
  NAME hal_backends
  SOURCES src/setup.cpp src/cia402_arm.cpp
  DEPS sketchbot::config sketchbot::hal_loopback sketchbot::hal_socketcan sketchbot::hal_mock
       sketchbot::hal_nao sketchbot::hal_nao_sim sketchbot::hal_canopen sketchbot::hal_canopen_sim)
