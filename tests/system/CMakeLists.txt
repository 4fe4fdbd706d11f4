# System tests: the programs run as processes, end to end, on the simulated arms (CTest label
# system).
sketchbot_test(NAME sketchd_process SOURCES sketchd_process_test.cpp NEEDS sketchd)
sketchbot_test(NAME fault_matrix SOURCES fault_matrix_test.cpp
               DEPS sketchbot::rt sketchbot::hal_backends NEEDS sketchd TIMEOUT 300)
sketchbot_test(NAME nao_process SOURCES nao_process_test.cpp DEPS sketchbot::rt
               NEEDS sketchd sketch-lola-sim sketch-calibrate
               TIMEOUT 300 GROUPS NaoProcess LolaDrawProcess LolaFaultProcess)
# The robot bundle: cmake --install of this build, and the installed sketchd drawing the house.
sketchbot_test(NAME bundle SOURCES bundle_test.cpp
               NEEDS sketchd sketch-calibrate sketch-jitter sketch-kin sketch-sim sketch-lola-sim)
target_compile_definitions(test_bundle PRIVATE SKETCHBOT_CMAKE_COMMAND="${CMAKE_COMMAND}"
                                               SKETCHBOT_BUILD_DIR="${CMAKE_BINARY_DIR}")
if(SKETCHBOT_SANITIZE STREQUAL "")  # the 8 MiB bound is the robot's, not an instrumented build's
  target_compile_definitions(test_bundle PRIVATE SKETCHBOT_BUNDLE_SIZE_BOUND)
endif()
# Pens, pen changes and refills on the loopback arm (sketch-plan's layers, sketchd's waits).
sketchbot_test(NAME pens SOURCES pens_test.cpp DEPS sketchbot::rt NEEDS sketchd TIMEOUT 300)
if(SKETCHBOT_WITH_VISION)
  add_dependencies(test_pens sketch-plan sketch-render)
  target_compile_definitions(test_pens PRIVATE SKETCHBOT_TEST_WITH_RENDER)
endif()
sketchbot_test(NAME robot_workflow SOURCES robot_workflow_test.cpp DEPS sketchbot::rt
               NEEDS sketchd
               TIMEOUT 300)
if(SKETCHBOT_WITH_VISION)  # sketch-render draws the stopped and the resumed run as one
  add_dependencies(test_robot_workflow sketch-render)
  target_compile_definitions(test_robot_workflow PRIVATE SKETCHBOT_TEST_WITH_RENDER)
endif()
set_tests_properties(sketchd_process fault_matrix nao_process nao_process_1 nao_process_2 pens
                     bundle PROPERTIES LABELS system)
# The host workflows at the robot (teach-in: `tools`; pause, resume, touch-off, dry run): on
# the real clock, about 70 s; the cross builds' test presets leave them out (label workflow),
# the native and sanitizer builds run them.
set_tests_properties(robot_workflow PROPERTIES LABELS "system;workflow")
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
# The rigs whose ticks come from a simulator at SCHED_FIFO take turns (RESOURCE_LOCK
# fifo_clock): LoLA's process runs here, hal_nao's LoLA and DCM rigs, and hil_vcan (user-mode
# Linux at FIFO 40). Each has two or more FIFO threads with 10-12 ms deadlines, and two at once
# put more of them on the two cores than they can serve: the higher one delays the lower
# however idle the rest of the machine is (a plain `ctest -j2` saw nao_process_2 stop on 30
# overruns in 1062 cycles, its ticks' p99 28 ms, beside nao_process_1). The loopback
# workflows and the fault matrix take turns too (their loops at FIFO 50): beside them a TSan
# run's touch-off over LoLA stopped on a feedback timeout (3 packets missed in a row). The
# other tests still run beside them.
set_tests_properties(nao_process_1 nao_process_2 robot_workflow fault_matrix
                     PROPERTIES RESOURCE_LOCK fifo_clock)
if(CMAKE_CROSSCOMPILING_EMULATOR MATCHES "qemu-i386")
  set_tests_properties(nao_process_1 nao_process_2 PROPERTIES DISABLED TRUE)
endif()
if(SKETCHBOT_WITH_VISION)
  sketchbot_test(NAME sketch_draw SOURCES sketch_draw_test.cpp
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
  sketchbot_test(NAME live_view SOURCES live_view_test.cpp
                 DEPS sketchbot::opencv_imgcodecs NEEDS sketchd TIMEOUT 120)
  set_tests_properties(live_view PROPERTIES LABELS system)
endif()
# Soak: 10 minutes on the real clock; not in the default run (label soak, docs/reliability.md).
sketchbot_test(NAME soak SOURCES soak_test.cpp
               DEPS sketchbot::rt sketchbot::hal_backends sketchbot_test_alloc TIMEOUT 1500)
set_tests_properties(soak PROPERTIES LABELS soak)
