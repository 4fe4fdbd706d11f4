# libFuzzer targets (the `fuzz` preset: clang-22, -fsanitize=fuzzer with ASan+UBSan). Each
# reads one kind of hostile input; tests/fuzz/run-fuzz.sh runs them over their seeds
# (tests/fuzz/seeds/<target>/) and regression inputs, then fuzzes each for a bounded time.
if(NOT SKETCHBOT_SANITIZE STREQUAL "fuzzer")
  message(FATAL_ERROR "tests/fuzz needs SKETCHBOT_SANITIZE=fuzzer (the fuzz preset)")
endif()
add_custom_target(fuzzers)
function(sketchbot_fuzzer name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE sketchbot_defaults ${ARGN})
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  add_dependencies(fuzzers ${name})
endfunction()
sketchbot_fuzzer(fuzz_config sketchbot::hal_backends)
sketchbot_fuzzer(fuzz_plan sketchbot::motion sketchbot::hal_backends)
target_compile_definitions(fuzz_plan
                           PRIVATE SKETCHBOT_FUZZ_CONFIG="${PROJECT_SOURCE_DIR}/config/loopback.yaml")
sketchbot_fuzzer(fuzz_log sketchbot::vision_plan sketchbot::motion)
sketchbot_fuzzer(fuzz_candump sketchbot::hal_can)
sketchbot_fuzzer(fuzz_mit sketchbot::hal_mit)
sketchbot_fuzzer(fuzz_image sketchbot::vision)
sketchbot_fuzzer(fuzz_svg sketchbot::vision)
sketchbot_fuzzer(fuzz_lola sketchbot::hal_nao)
sketchbot_fuzzer(fuzz_canopen sketchbot::hal_canopen_sim)
