# CppUTest suites, one executable per area, each registered with CTest. Each test folder has its
# own CMakeLists.txt (its executables and their CTest entries' properties); this one holds what
# they share: the support library, the allocation counter and sketchbot_test().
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

# The allocation counter (support/alloc_counter.hpp): replaces the global operator new, so link
# it only into the executables that count.
add_library(sketchbot_test_alloc STATIC support/alloc_counter.cpp)
target_link_libraries(sketchbot_test_alloc PUBLIC sketchbot_test_support PRIVATE sketchbot_defaults)

add_subdirectory(core)
add_subdirectory(config)
add_subdirectory(kinematics)
add_subdirectory(motion)
add_subdirectory(rt)
add_subdirectory(tools)
add_subdirectory(vision)
add_subdirectory(hal)
add_subdirectory(system)
add_subdirectory(layering)
add_subdirectory(hil)
