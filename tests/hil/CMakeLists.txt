if(CMAKE_CROSSCOMPILING)
  # The hardware-in-the-loop suite boots user-mode Linux of the build machine: a cross build
  # cannot run it (docs/cross.md). Every other suite runs under the emulator.
  message(STATUS "hil_vcan: not part of a cross build (it needs the build machine's kernel or user-mode Linux)")
  return()
endif()
# Hardware-in-the-loop on real vcan (tests/hil/run-hil.sh): on the host when it has vcan,
# else inside Debian's user-mode Linux, else skipped (exit 77). Only in plain builds: sanitizer
# runtimes do not run in UML, so sanitizer builds do not build the suite either.
if(NOT SKETCHBOT_SANITIZE STREQUAL "")
  return()
endif()
add_executable(test_hil hil_test.cpp hil_cia402_test.cpp)
target_link_libraries(test_hil PRIVATE sketchbot_defaults sketchbot_test_support
                                       sketchbot::hal_backends sketchbot_test_alloc)
add_dependencies(test_hil sketch-sim sketchd)
add_library(sketchbot_uml_shim SHARED uml_xstate_shim.cpp)
target_link_libraries(sketchbot_uml_shim PRIVATE sketchbot_defaults ${CMAKE_DL_LIBS})
add_test(NAME hil_vcan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run-hil.sh
                               $<TARGET_FILE_DIR:test_hil> $<TARGET_FILE:sketchbot_uml_shim>)
# Beside the other tests: user-mode Linux runs at SCHED_FIFO 40 on the host where the test is
# root (run-hil.sh), so their load does not stall the CAN peers inside it. At normal priority,
# under two CPU hogs, it failed every run (degraded replies in the tracking test).
# It takes turns with the other FIFO suites (tests/system/CMakeLists.txt, fifo_clock): theirs
# run above FIFO 40 and delayed the drives' answers inside it.
set_tests_properties(hil_vcan PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS realtime
                                         RESOURCE_LOCK fifo_clock)
