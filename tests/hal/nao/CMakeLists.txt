# The NAO side: LoLA's codec against msgpack-c where its headers are installed (header-only;
# libmsgpack-cxx-dev), the LoLA backend against LoLA's simulated server, the DCM fake and the
# DCM backend, the simulated body, the settings.
find_path(SKETCHBOT_MSGPACK_C_INCLUDE msgpack.hpp)
sketchbot_test(
  NAME hal_nao
  SOURCES lola_codec_test.cpp lola_backend_test.cpp dcm_test.cpp plant_test.cpp
          nao_settings_test.cpp
  DEPS sketchbot::hal_nao_sim sketchbot::hal_setup Threads::Threads sketchbot_test_alloc
  TIMEOUT 300
  # The simulated body's tests (hal_nao_plant) need no clock, and its thermal test simulates
  # 20 minutes: 0.7 s natively, 25 s under qemu-aarch64, 82 s under qemu-i386. Apart, they run
  # beside other tests where hal_nao's real-clock tests run alone.
  APART Plant)
# The LoLA and DCM backends against their simulated servers on the real clock (label realtime,
# with hil_vcan: tests/load/run-under-load.sh runs them under load).
set_tests_properties(hal_nao PROPERTIES LABELS realtime RESOURCE_LOCK fifo_clock)
if(SKETCHBOT_MSGPACK_C_INCLUDE)
  target_include_directories(test_hal_nao SYSTEM PRIVATE ${SKETCHBOT_MSGPACK_C_INCLUDE})
  target_compile_definitions(test_hal_nao PRIVATE SKETCHBOT_HAVE_MSGPACK_C=1)
else()
  message(STATUS "hal_nao: msgpack-c not found; LoLA's codec is tested without its reference")
  target_compile_definitions(test_hal_nao PRIVATE SKETCHBOT_HAVE_MSGPACK_C=0)
endif()
