# The set-up reader and backend factory: the one place of the HAL that knows every backend.
sketchbot_library(
  NAME hal_backends
  SOURCES src/setup.cpp
  DEPS sketchbot::config sketchbot::hal_loopback sketchbot::hal_socketcan sketchbot::hal_mock
       sketchbot::hal_nao sketchbot::hal_nao_sim)
