# The NAO side (docs/nao.md): LoLA's msgpack codec and socket, the DCM's link and mailbox,
# the arm mapping both backends share, and one backend per interface. sim/ holds the
# simulators they are tested against (sketch-lola-sim's server, the DCM fake); naoqi/ the thin
# binding to the real DCM, built only with the NAOqi SDK (SKETCHBOT_WITH_NAOQI).
find_package(Threads REQUIRED)
sketchbot_library(NAME hal_nao_settings SOURCES src/nao_settings.cpp src/buttons.cpp
                  DEPS sketchbot::hal sketchbot::config HEADERS_OF hal_nao)
sketchbot_library(
  NAME hal_nao
  SOURCES src/msgpack.cpp src/lola_codec.cpp src/arm.cpp src/arm_gravity.cpp src/lola_transport.cpp
          src/lola_backend.cpp src/dcm_backend.cpp
  DEPS sketchbot::hal sketchbot::config sketchbot::hal_nao_settings Threads::Threads)
add_subdirectory(sim)
if(SKETCHBOT_WITH_NAOQI)
  add_subdirectory(naoqi)
endif()
