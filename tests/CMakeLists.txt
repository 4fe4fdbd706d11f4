# CppUTest suites, one executable per area, each registered with CTest.
find_package(Threads REQUIRED)
add_library(sketchbot_test_support STATIC support/test_main.cpp support/process.cpp support/json.cpp)
target_include_directories(sketchbot_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sketchbot_test_support PUBLIC PkgConfig::CPPUTEST PRIVATE sketchbot::config sketchbot_defaults)
target_compile_definitions(
  sketchbot_test_support
  # No CppUTest `new` macros: they break system headers included after TestHarness.h.
  PUBLIC CPPUTEST_MEM_LEAK_DETECTION_DISABLED
         SKETCHBOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}"
         SKETCHBOT_BIN_DIR="${CMAKE_RUNTIME_OUTPUT_DIRECTORY}")

# A cross build runs its tests under the toolchain's emulator (CTest adds it to the command);
# the tests that start our programs get it through SKETCHBOT_TEST_EMULATOR.
set(_test_env "")
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  list(GET CMAKE_CROSSCOMPILING_EMULATOR 0 _emu)
  find_program(_emu_path ${_emu} REQUIRED)
  set(_emu_words ${CMAKE_CROSSCOMPILING_EMULATOR})
  list(REMOVE_AT _emu_words 0)
  list(PREPEND _emu_words ${_emu_path})
  list(JOIN _emu_words " " _emu_line)
  set(_test_env "SKETCHBOT_TEST_EMULATOR=${_emu_line}")
endif()

# sketchbot_test(NAME <name> SOURCES ... DEPS ...): test_<name>, run by CTest as <name>.
# GROUPS: the CppUTest groups, each its own CTest entry (the first named NAME, the others
# NAME_<n>), so that long groups run side by side; without it one entry runs them all.
# APART: groups that run as their own entry NAME_<group in lower case>, the entry NAME runs
# the rest.
function(sketchbot_test)
  cmake_parse_arguments(ARG "" "NAME;TIMEOUT" "SOURCES;DEPS;NEEDS;GROUPS;APART" ${ARGN})
  add_executable(test_${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(test_${ARG_NAME} PRIVATE sketchbot_defaults sketchbot_test_support
                                                 ${ARG_DEPS})
  set(names)
  if(ARG_GROUPS)
    set(n 0)
    foreach(g IN LISTS ARG_GROUPS)
      if(n EQUAL 0)
        set(name ${ARG_NAME})
      else()
        set(name ${ARG_NAME}_${n})
      endif()
      add_test(NAME ${name} COMMAND test_${ARG_NAME} -c -sg ${g})
      list(APPEND names ${name})
      math(EXPR n "${n} + 1")
    endforeach()
  else()
    set(rest)
    set(names ${ARG_NAME})
    foreach(g IN LISTS ARG_APART)
      string(TOLOWER ${g} lower)
      add_test(NAME ${ARG_NAME}_${lower} COMMAND test_${ARG_NAME} -c -sg ${g})
      list(APPEND names ${ARG_NAME}_${lower})
      list(APPEND rest -xsg ${g})
    endforeach()
    add_test(NAME ${ARG_NAME} COMMAND test_${ARG_NAME} -c ${rest})
  endif()
  if(_test_env)
    set_tests_properties(${names} PROPERTIES ENVIRONMENT "${_test_env}")
  endif()
  if(ARG_NEEDS)
    add_dependencies(test_${ARG_NAME} ${ARG_NEEDS})
  endif()
  if(ARG_TIMEOUT)
    set_tests_properties(${names} PROPERTIES TIMEOUT ${ARG_TIMEOUT})
  endif()
endfunction()

sketchbot_test(NAME core SOURCES core/core_test.cpp DEPS sketchbot::core Threads::Threads)
sketchbot_test(NAME config SOURCES config/yaml_reader_test.cpp config/loader_test.cpp
               DEPS sketchbot::hal_backends sketchbot::motion)
sketchbot_test(
  NAME kinematics
  SOURCES kinematics/fk_test.cpp kinematics/ik_test.cpp kinematics/arm_model_test.cpp
          kinematics/image_map_test.cpp kinematics/calibration_test.cpp
          kinematics/alloc_test.cpp support/alloc_counter.cpp
  DEPS sketchbot::kinematics sketchbot::motion sketchbot::hal_backends)
set(_view_tests "")
if(SKETCHBOT_WITH_VIEW)
  set(_view_tests tools/sketchd/live_view_test.cpp)
endif()
sketchbot_test(NAME sketchd SOURCES tools/sketchd/sketchd_cli_test.cpp tools/sketchd/resume_test.cpp
                              tools/sketchd/yaml_edit_test.cpp ${_view_tests}
               DEPS sketchbot_sketchd_cli)
if(SKETCHBOT_WITH_VIEW)
  target_link_libraries(test_sketchd PRIVATE PkgConfig::HTTPLIB)
endif()
sketchbot_test(NAME motion
               SOURCES motion/plan_test.cpp motion/timed_path_test.cpp motion/log_format_test.cpp
                       support/alloc_counter.cpp
               DEPS sketchbot::motion sketchbot::hal_backends)
sketchbot_test(
  NAME rt
  SOURCES rt/pid_test.cpp rt/controller_test.cpp rt/timing_test.cpp rt/loop_test.cpp
          rt/loop_alloc_test.cpp rt/session_test.cpp rt/run_stats_test.cpp support/alloc_counter.cpp
  DEPS sketchbot::rt sketchbot::hal_backends)
sketchbot_test(NAME tools SOURCES tools/sketch_kin_test.cpp tools/sketch_calibrate_test.cpp
                                  tools/sketch_calibrate_teach_test.cpp
                                  tools/sketch_sim_test.cpp tools/sketch_jitter_test.cpp
               DEPS sketchbot::hal_backends sketchbot::motion Eigen3::Eigen
               NEEDS sketch-kin sketch-calibrate sketch-sim sketch-jitter sketch-lola-sim
               # `tools` is the teach-in (28 s on the real clock), tools_1… the rest.
               GROUPS SketchCalibrateTeach SketchKin SketchCalibrate SketchSim SketchJitter)
if(SKETCHBOT_WITH_VISION)
  sketchbot_test(
    NAME vision
    SOURCES vision/image_io_test.cpp vision/trace_test.cpp vision/cleanup_test.cpp
            vision/order_test.cpp vision/prepare_test.cpp vision/ink_test.cpp
            vision/svg_input_test.cpp vision/postman_test.cpp vision/tone_test.cpp
    DEPS sketchbot::vision sketchbot::opencv_imgcodecs)
  sketchbot_test(NAME sketch_plan SOURCES tools/sketch_plan_test.cpp vision/plan_job_test.cpp
                                         tools/common/flags_test.cpp
                 DEPS sketchbot::vision_plan sketchbot::motion sketchbot::opencv_imgcodecs
                      sketchbot_toolsupport
                 NEEDS sketch-plan sketchd)
endif()
sketchbot_test(
  NAME hal_can
  SOURCES hal/mit/mit_codec_test.cpp hal/can/candump_test.cpp hal/can/bus_load_test.cpp
          hal/can/inprocess_bus_test.cpp hal/can/rig_test.cpp hal/mit/actuator_sim_test.cpp
  DEPS sketchbot::hal_can sketchbot::hal_mit_sim)
sketchbot_test(NAME hal_canopen
               SOURCES hal/canopen/canopen_codec_test.cpp hal/canopen/drive_sim_test.cpp
                       hal/canopen/cia402_backend_test.cpp hal/canopen/cia402_settings_test.cpp
                       support/alloc_counter.cpp
               DEPS sketchbot::hal_backends)
sketchbot_test(NAME hal_backends SOURCES hal/mit/mit_backend_test.cpp hal/mit/mit_settings_test.cpp
               hal/mock/mock_backend_test.cpp
               hal/backends/backend_alloc_test.cpp hal/backends/registry_test.cpp support/alloc_counter.cpp
               DEPS sketchbot::hal_backends)
# The NAO side: LoLA's codec against msgpack-c where its headers are installed (header-only;
# libmsgpack-cxx-dev), the LoLA backend against LoLA's simulated server, the DCM fake and the
# DCM backend.
find_path(SKETCHBOT_MSGPACK_C_INCLUDE msgpack.hpp)
sketchbot_test(
  NAME hal_nao
  SOURCES hal/nao/lola_codec_test.cpp hal/nao/lola_backend_test.cpp hal/nao/dcm_test.cpp
          hal/nao/plant_test.cpp hal/nao/nao_settings_test.cpp
          support/alloc_counter.cpp
  DEPS sketchbot::hal_nao_sim sketchbot::hal_setup Threads::Threads TIMEOUT 300
  # The simulated body's tests (hal_nao_plant) need no clock, and its thermal test simulates
  # 20 minutes: 0.7 s natively, 25 s under qemu-aarch64, 82 s under qemu-i386. Apart, they run
  # beside other tests where hal_nao's real-clock tests run alone.
  APART Plant)
# System tests: the programs run as processes, end to end, on the simulated arms (CTest label
# system; tests/system/).
sketchbot_test(NAME sketchd_process SOURCES system/sketchd_process_test.cpp NEEDS sketchd)
sketchbot_test(NAME fault_matrix SOURCES system/fault_matrix_test.cpp
               DEPS sketchbot::rt sketchbot::hal_backends NEEDS sketchd TIMEOUT 300)
sketchbot_test(NAME nao_process SOURCES system/nao_process_test.cpp DEPS sketchbot::rt
               NEEDS sketchd sketch-lola-sim
               TIMEOUT 300 GROUPS NaoProcess LolaDrawProcess LolaFaultProcess)
sketchbot_test(NAME robot_workflow SOURCES system/robot_workflow_test.cpp DEPS sketchbot::rt
               NEEDS sketchd
               TIMEOUT 300)
if(SKETCHBOT_WITH_VISION)  # sketch-render draws the stopped and the resumed run as one
  add_dependencies(test_robot_workflow sketch-render)
  target_compile_definitions(test_robot_workflow PRIVATE SKETCHBOT_TEST_WITH_RENDER)
endif()
set_tests_properties(sketchd_process fault_matrix nao_process nao_process_1 nao_process_2
                     PROPERTIES LABELS system)
# hal_nao's LoLA and DCM backends against their simulated servers on the real clock (label
# realtime, with hil_vcan: tests/load/run-under-load.sh runs them under load).
set_tests_properties(hal_nao PROPERTIES LABELS realtime)
# The host workflows at the robot (teach-in: `tools`; pause, resume, touch-off, dry run): on
# the real clock, about 70 s; the cross builds' test presets leave them out (label workflow),
# the native and sanitizer builds run them.
set_tests_properties(robot_workflow PROPERTIES LABELS "system;workflow")
set_tests_properties(tools PROPERTIES LABELS workflow)
# The real-time tests (sketch-lola-sim's 12 ms ticks, sketchd on the real clock, hal_nao's LoLA
# and DCM rigs, the teach-in, the workflows) run beside the others in every build: where the
# test is root their loops and simulators run at SCHED_FIFO (tests/support realtime_setup,
# realtime_sim_args, FifoScope), so the CPU-bound tests beside them, a sanitizer's slow-down or
# two CPU hogs (tests/load/run-under-load.sh) do not make them miss deadlines. At normal
# priority they had to run alone under the sanitizers and emulators (a TSan run's LoLA feedback
# timeout, an aarch64 run's missed LoLA packets in a stiffness ramp), and natively the touch-off
# over LoLA beside the workflows found the paper 1.1 mm high (its simulator's packets late).
# sketchd on LoLA's 12 ms clock against sketch-lola-sim, both under qemu-i386 (a NAO V5 build
# on a kernel without 32-bit support): there the loop's compute reached 9.8 ms of the 12 and a
# run alone stopped on a feedback timeout (65 ms old, at most 48). The V5 has no LoLA (the
# DCM); LoLA's process runs are held natively, under qemu-aarch64 and in the sanitizer builds,
# hal_nao's LoLA tests run here too. CTest lists them as not run (Disabled).
if(CMAKE_CROSSCOMPILING_EMULATOR MATCHES "qemu-i386")
  set_tests_properties(nao_process_1 nao_process_2 PROPERTIES DISABLED TRUE)
endif()
if(SKETCHBOT_WITH_VISION)
  sketchbot_test(NAME sketch_draw SOURCES system/sketch_draw_test.cpp
                 DEPS sketchbot::vision sketchbot::opencv_imgcodecs sketchbot::rt
                 NEEDS sketch-plan sketchd sketch-render)
  set_tests_properties(sketch_draw PROPERTIES LABELS system)
endif()
if(SKETCHBOT_WITH_VISION)
  # sketch-plan and sketch-render read set-ups through hal_setup: no backend in their binaries.
  add_test(NAME offline_tools_link_no_backend
           COMMAND ${CMAKE_COMMAND} -DNM=${CMAKE_NM}
                   "-DOFFLINE=$<TARGET_FILE:sketch-plan>;$<TARGET_FILE:sketch-render>"
                   -DCONTROL=$<TARGET_FILE:sketchd>
                   -P ${PROJECT_SOURCE_DIR}/toolchain/check-no-backend.cmake)
endif()
if(SKETCHBOT_WITH_VISION AND SKETCHBOT_WITH_VIEW)
  # The live page in a real browser (Debian's chromium, headless).
  sketchbot_test(NAME live_view SOURCES system/live_view_test.cpp
                 DEPS sketchbot::opencv_imgcodecs NEEDS sketchd TIMEOUT 120)
  set_tests_properties(live_view PROPERTIES LABELS system)
endif()
# Soak: 10 minutes on the real clock; not in the default run (label soak, docs/reliability.md).
sketchbot_test(NAME soak SOURCES system/soak_test.cpp support/alloc_counter.cpp
               DEPS sketchbot::rt sketchbot::hal_backends TIMEOUT 1500)
set_tests_properties(soak PROPERTIES LABELS soak)
if(SKETCHBOT_MSGPACK_C_INCLUDE)
  target_include_directories(test_hal_nao SYSTEM PRIVATE ${SKETCHBOT_MSGPACK_C_INCLUDE})
  target_compile_definitions(test_hal_nao PRIVATE SKETCHBOT_HAVE_MSGPACK_C=1)
else()
  message(STATUS "hal_nao: msgpack-c not found; LoLA's codec is tested without its reference")
  target_compile_definitions(test_hal_nao PRIVATE SKETCHBOT_HAVE_MSGPACK_C=0)
endif()

# The layering of docs/architecture.md: every link and include of our libraries is allowed
# (the configure step already refuses forbidden links), and the checker finds each of the eight
# violations planted in tests/layering/bad/ (three links, four includes, one of the programs').
add_test(NAME layering
         COMMAND ${CMAKE_COMMAND} -DROOT=${PROJECT_SOURCE_DIR}
                 -DLINKS=${CMAKE_BINARY_DIR}/layering-links.txt
                 -P ${PROJECT_SOURCE_DIR}/toolchain/check-layering.cmake)
add_test(NAME layering_catches_violations
         COMMAND ${CMAKE_COMMAND} -DROOT=${CMAKE_CURRENT_SOURCE_DIR}/layering/bad
                 -DLINKS=${CMAKE_CURRENT_SOURCE_DIR}/layering/bad/links.txt
                 -P ${PROJECT_SOURCE_DIR}/toolchain/check-layering.cmake)
set_tests_properties(
  layering_catches_violations
  PROPERTIES PASS_REGULAR_EXPRESSION
             "layering: 8 violation.*rt' links 'hal_backends'.*kinematics' links 'config'.*vision_plan' links 'rt'.*kinematics/src/bad.cpp: includes \"sketchbot/config/robot_config.hpp\".*rt/src/bad.cpp: includes \"common/cli_support.hpp\".*rt/src/bad.cpp: includes \"sketchbot/hal/loopback/loopback_backend.hpp\".*vision/src/bad.cpp: includes \"sketchbot/rt/loop.hpp\".*rt/src/bad.cpp: includes a header of the programs")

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
add_executable(test_hil hil/hil_test.cpp hil/hil_cia402_test.cpp support/alloc_counter.cpp)
target_link_libraries(test_hil PRIVATE sketchbot_defaults sketchbot_test_support
                                       sketchbot::hal_backends)
add_dependencies(test_hil sketch-sim sketchd)
add_library(sketchbot_uml_shim SHARED hil/uml_xstate_shim.cpp)
target_link_libraries(sketchbot_uml_shim PRIVATE sketchbot_defaults ${CMAKE_DL_LIBS})
add_test(NAME hil_vcan COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/hil/run-hil.sh
                               $<TARGET_FILE_DIR:test_hil> $<TARGET_FILE:sketchbot_uml_shim>)
# Beside the other tests: user-mode Linux runs at SCHED_FIFO 40 on the host where the test is
# root (run-hil.sh), so their load does not stall the CAN peers inside it. At normal priority,
# under two CPU hogs, it failed every run (degraded replies in the tracking test).
set_tests_properties(hil_vcan PROPERTIES SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS realtime)
