# The factory: the backend a robot set-up (config/) names.
sketchbot_library(
  NAME hal_backends
  SOURCES src/make_backend.cpp
  DEPS sketchbot::config sketchbot::hal_loopback sketchbot::hal_socketcan sketchbot::hal_mock sketchbot::hal_nao sketchbot::hal_nao_sim)
