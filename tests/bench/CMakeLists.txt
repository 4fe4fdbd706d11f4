# Google Benchmark programs (preset `bench`). Figures and commands: docs/.
find_package(benchmark REQUIRED)
# Orocos KDL is the IK reference of bench_kinematics; a cross build (docs/cross.md) may go
# without it and builds the other benchmarks.
if(CMAKE_CROSSCOMPILING)
  find_package(orocos_kdl QUIET)
else()
  find_package(orocos_kdl REQUIRED)
endif()

if(orocos_kdl_FOUND)
  add_executable(bench_kinematics kinematics_bench.cpp)
  target_link_libraries(bench_kinematics PRIVATE sketchbot_defaults sketchbot::kinematics
                                                 benchmark::benchmark ${orocos_kdl_LIBRARIES})
  target_include_directories(bench_kinematics SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS})
else()
  message(STATUS "bench_kinematics: not built (no Orocos KDL for this target)")
endif()

add_executable(bench_hal hal_bench.cpp)
target_link_libraries(bench_hal PRIVATE sketchbot_defaults sketchbot::hal_backends
                                        benchmark::benchmark)
target_compile_definitions(bench_hal PRIVATE SKETCHBOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_rt rt_bench.cpp)
target_link_libraries(bench_rt PRIVATE sketchbot_defaults sketchbot::rt sketchbot::hal_backends
                                       benchmark::benchmark)
target_compile_definitions(bench_rt PRIVATE SKETCHBOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

if(SKETCHBOT_WITH_VISION)
  add_executable(bench_vision vision_bench.cpp)
  target_link_libraries(bench_vision PRIVATE sketchbot_defaults sketchbot::vision
                                             sketchbot::opencv_imgcodecs
                                             benchmark::benchmark)
  target_compile_definitions(bench_vision PRIVATE SKETCHBOT_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# `benchmarks`: every benchmark program this build has (the bench build preset builds only it).
add_custom_target(benchmarks)
foreach(b bench_kinematics bench_hal bench_rt bench_vision)
  if(TARGET ${b})
    add_dependencies(benchmarks ${b})
  endif()
endforeach()
