# Compiler settings shared by every target of ours (not by third-party code).
add_library(sketchbot_defaults INTERFACE)
target_compile_options(sketchbot_defaults INTERFACE -Wall -Wextra -Werror -Wshadow -Wconversion
                                                    -Wno-sign-conversion -Wnon-virtual-dtor)

if(SKETCHBOT_SANITIZE STREQUAL "address")
  set(_san -fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer)
elseif(SKETCHBOT_SANITIZE STREQUAL "thread")
  set(_san -fsanitize=thread -fno-omit-frame-pointer)
elseif(SKETCHBOT_SANITIZE STREQUAL "fuzzer")
  # libFuzzer's coverage on our code (the fuzz targets link -fsanitize=fuzzer), ASan + UBSan.
  set(_san -fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=all
           -fno-omit-frame-pointer)
elseif(SKETCHBOT_SANITIZE STREQUAL "realtime")
  # RealtimeSanitizer: any allocation, lock or blocking call inside a SKETCHBOT_NONBLOCKING
  # function (and what it calls) is reported. -Wfunction-effects is the compile-time half,
  # which would demand the marker on every callee: off, the run-time half is the check.
  set(_san -fsanitize=realtime -fno-omit-frame-pointer)
  target_compile_options(sketchbot_defaults INTERFACE -Wno-function-effects)
elseif(NOT SKETCHBOT_SANITIZE STREQUAL "")
  message(FATAL_ERROR
          "SKETCHBOT_SANITIZE must be '', 'address', 'thread', 'fuzzer' or 'realtime', not "
          "'${SKETCHBOT_SANITIZE}'")
endif()
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  # clang-22 on Debian 12's libstdc++ 12: std::stable_sort's get_temporary_buffer is deprecated
  # there (a library matter; GCC builds keep the warning for our own code).
  target_compile_options(sketchbot_defaults INTERFACE -Wno-deprecated-declarations)
endif()
if(_san)
  target_compile_options(sketchbot_defaults INTERFACE ${_san})
  target_link_options(sketchbot_defaults INTERFACE ${_san})
  target_compile_definitions(sketchbot_defaults INTERFACE SKETCHBOT_SANITIZER=1)
endif()

# sketchbot_library(NAME <short> SOURCES ... DEPS ... [HEADERS_OF ...]): builds
# sketchbot_<short>, aliased sketchbot::<short>, with public headers under
# <dir>/include/sketchbot/<short>/. HEADERS_OF: libraries whose headers it uses without linking
# them (a settings reader uses its backend's option types, not its I/O).
function(sketchbot_library)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS;PRIVATE_DEPS;HEADERS_OF" ${ARGN})
  set(target sketchbot_${ARG_NAME})
  if(ARG_SOURCES)
    add_library(${target} STATIC ${ARG_SOURCES})
    target_include_directories(${target} PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
    foreach(h IN LISTS ARG_HEADERS_OF)
      target_include_directories(
        ${target} PUBLIC $<TARGET_PROPERTY:sketchbot_${h},INTERFACE_INCLUDE_DIRECTORIES>)
    endforeach()
    target_link_libraries(${target} PUBLIC ${ARG_DEPS} PRIVATE sketchbot_defaults ${ARG_PRIVATE_DEPS})
  else()
    add_library(${target} INTERFACE)
    target_include_directories(${target} INTERFACE ${CMAKE_CURRENT_SOURCE_DIR}/include)
    target_link_libraries(${target} INTERFACE ${ARG_DEPS})
  endif()
  add_library(sketchbot::${ARG_NAME} ALIAS ${target})
endfunction()

# sketchbot_executable(NAME <name> SOURCES ... DEPS ...): a program in <build>/bin/.
function(sketchbot_executable)
  cmake_parse_arguments(ARG "" "NAME" "SOURCES;DEPS" ${ARGN})
  add_executable(${ARG_NAME} ${ARG_SOURCES})
  target_link_libraries(${ARG_NAME} PRIVATE sketchbot_defaults ${ARG_DEPS})
  if(SKETCHBOT_STATIC_EXECUTABLES)
    target_link_options(${ARG_NAME} PRIVATE -static)
  endif()
endfunction()
