# sketchbot: a robot arm that draws. See README.md for the layout and docs/ for formats.
cmake_minimum_required(VERSION 3.25)
project(sketchbot VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/toolchain/cmake)

# Host-only parts. Robot-side cross builds switch these off and need neither OpenCV nor the
# test and benchmark frameworks.
option(SKETCHBOT_WITH_VISION "Build vision/ and the tools that need OpenCV" ON)
option(SKETCHBOT_WITH_VIEW "sketchd --view: the live page (cpp-httplib; host builds)" ON)
option(SKETCHBOT_BUILD_TESTS "Build the CppUTest suites and register them with CTest" ON)
option(SKETCHBOT_BUILD_BENCHMARKS "Build the Google Benchmark programs" OFF)
# The robot's C library is older than the build machine's: link the programs statically
# (on in the NAO presets; docs/cross.md). Tests stay dynamic (their allocation counter
# interposes malloc, which a static glibc does not allow).
option(SKETCHBOT_WITH_NAOQI
       "Build the DCM binding and the NAOqi module (needs the NAOqi C++ SDK: NAOQI_SDK)" OFF)
option(SKETCHBOT_STATIC_EXECUTABLES "Link the programs (not the tests) statically" OFF)
set(SKETCHBOT_SANITIZE "" CACHE STRING
    "Sanitizer build: '', 'address' (ASan+UBSan), 'thread', 'fuzzer' (libFuzzer) or 'realtime'")
set_property(CACHE SKETCHBOT_SANITIZE PROPERTY STRINGS "" address thread fuzzer realtime)
option(SKETCHBOT_BUILD_FUZZERS "Build the libFuzzer targets (tests/fuzz; the fuzz preset)" OFF)

include(SketchbotDefaults)

# Debian's ccache where it is installed (toolchain/install-deps.sh build): a build of sources
# it has compiled before (another build directory, another clone, the next CI run) takes them
# from its cache. Without it, or with SKETCHBOT_CCACHE=OFF, the compiler runs directly. The
# cache's settings are ccache's own (CCACHE_DIR, CCACHE_BASEDIR: .ci/run sets the clone as
# the base, so that another clone's objects match).
option(SKETCHBOT_CCACHE "Compile through ccache where it is installed" ON)
if(SKETCHBOT_CCACHE AND NOT CMAKE_CXX_COMPILER_LAUNCHER)
  find_program(SKETCHBOT_CCACHE_PROGRAM ccache)
  if(SKETCHBOT_CCACHE_PROGRAM)
    set(CMAKE_CXX_COMPILER_LAUNCHER ${SKETCHBOT_CCACHE_PROGRAM})
    message(STATUS "Compiling through ${SKETCHBOT_CCACHE_PROGRAM}")
  endif()
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
if(SKETCHBOT_STATIC_EXECUTABLES)
  # Static programs need the archives (libyaml.a) where pkg-config names a library.
  set(CMAKE_FIND_LIBRARY_SUFFIXES .a)
endif()
pkg_check_modules(YAML REQUIRED IMPORTED_TARGET yaml-0.1)
if(SKETCHBOT_WITH_VIEW)
  pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
endif()
if(SKETCHBOT_WITH_VISION)
  find_package(SketchbotOpenCV REQUIRED)
  find_package(PNG REQUIRED)
  find_package(JPEG REQUIRED)
  find_package(LibXml2 REQUIRED)
endif()

add_subdirectory(config)
add_subdirectory(kinematics)
add_subdirectory(hal)
add_subdirectory(rt)
if(SKETCHBOT_WITH_VISION)
  add_subdirectory(vision)
endif()
add_subdirectory(tools)

if(SKETCHBOT_BUILD_BENCHMARKS)
  add_subdirectory(tests/bench)
endif()
if(SKETCHBOT_BUILD_FUZZERS)
  add_subdirectory(tests/fuzz)
endif()

# Every library's links against docs/architecture.md: a forbidden one stops the configure.
include(SketchbotLayering)
sketchbot_check_layering()

if(SKETCHBOT_BUILD_TESTS)
  enable_testing()
  # Debian 12's CppUTestConfig.cmake points at /usr/lib/include (a packaging bug); its
  # pkg-config file is right.
  pkg_check_modules(CPPUTEST REQUIRED IMPORTED_TARGET cpputest)
  # cpputest.pc names -lstdc++, which the C++ driver links anyway; dropped, so that cross builds
  # can link the C++ runtime statically (-static-libstdc++, toolchain/cross/common.cmake).
  foreach(_prop INTERFACE_LINK_LIBRARIES INTERFACE_LINK_OPTIONS)
    get_target_property(_items PkgConfig::CPPUTEST ${_prop})
    if(_items)
      list(FILTER _items EXCLUDE REGEX "^(-l)?stdc\\+\\+$")
      set_target_properties(PkgConfig::CPPUTEST PROPERTIES ${_prop} "${_items}")
    endif()
  endforeach()
  add_subdirectory(tests)
endif()
