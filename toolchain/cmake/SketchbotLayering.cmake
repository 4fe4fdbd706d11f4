# The layering of docs/architecture.md, checked: which of our libraries may link which, and
# which of our headers the files of each folder may include. Used at configure time (a
# forbidden link is a configure error) and by the CTest `layering` (toolchain/check-layering.cmake,
# which also checks the includes, and proves itself on tests/layering/bad/).

# Our libraries, each with the libraries of ours it may link directly. sketchbot_defaults (the
# compiler flags) is allowed everywhere; everything else of ours is a forbidden dependency.
set(SKETCHBOT_LAYERS
    "core:"
    "config:kinematics core"
    "kinematics:core"
    "hal:core"
    "hal_can:hal core"
    "hal_mit_settings:config hal core"
    "hal_mit_sim_settings:hal_mit_settings config hal core"
    "hal_canopen_settings:config hal core"
    "hal_canopen_sim_settings:hal_canopen_settings hal_mit_sim_settings hal_mit_settings config hal core"
    "hal_socketcan_settings:hal_mit_settings config hal core"
    "hal_loopback_settings:hal_mit_settings hal_mit_sim_settings config hal core"
    "hal_mock_settings:config hal core"
    "hal_nao_settings:config hal core"
    "hal_mit_sim:hal_mit hal_mit_sim_settings config hal_can hal core"
    "hal_mit:hal_mit_settings config hal_can hal core"
    "hal_canopen:hal_canopen_settings config hal_can hal core"
    "hal_canopen_sim:hal_canopen hal_canopen_sim_settings hal_mit_sim hal_mit config hal_can hal core"
    "hal_socketcan:hal_mit hal_socketcan_settings hal_can hal core"
    "hal_loopback:hal_mit hal_mit_sim hal_loopback_settings hal_can hal core"
    "hal_mock:hal_mock_settings config hal core"
    "hal_nao:hal_nao_settings config hal core"
    "hal_nao_sim:hal_nao hal core"
    "hal_nao_naoqi:hal_nao hal core"
    "hal_setup:hal_loopback_settings hal_socketcan_settings hal_mock_settings hal_nao_settings hal_canopen_settings hal_canopen_sim_settings hal_mit_settings hal_mit_sim_settings config hal core"
    "hal_backends:hal_setup config hal_loopback hal_socketcan hal_mock hal_nao hal_nao_sim hal_canopen hal_canopen_sim hal_mit hal_mit_sim hal_can hal core"
    "motion:config kinematics core"
    "rt:motion hal config kinematics core"
    "vision:kinematics core opencv"
    "vision_plan:vision motion kinematics config core")

# Folders of library code, each with the include prefixes (regular expressions on the path in
# #include "...") of ours its files may use. Standard and third-party headers use <...>.
set(SKETCHBOT_INCLUDE_RULES
    "hal/core:sketchbot/core/"
    "config:sketchbot/config/|sketchbot/kinematics/model_types.hpp|sketchbot/core/|[a-z_]+\\.hpp$"
    "kinematics:sketchbot/kinematics/|sketchbot/core/"
    "hal/include:sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/src:sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/can:sketchbot/hal/can/|sketchbot/hal/clock\\.hpp|sketchbot/core/"
    "hal/mit:sketchbot/config/|sketchbot/hal/mit/|sketchbot/hal/can/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/canopen:[a-z_]+\\.hpp$|sketchbot/config/|sketchbot/hal/canopen/|sketchbot/hal/mit/sim/actuator_model\\.hpp|sketchbot/hal/mit/sim/sim_settings\\.hpp|sketchbot/hal/can/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/socketcan:sketchbot/config/|sketchbot/hal/socketcan/|sketchbot/hal/mit/|sketchbot/hal/can/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/loopback:sketchbot/config/|sketchbot/hal/loopback/|sketchbot/hal/mit/|sketchbot/hal/can/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/mock:sketchbot/config/|sketchbot/hal/mock/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/nao:sketchbot/config/|sketchbot/kinematics/nao_geometry.hpp|sketchbot/hal/nao/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "hal/backends:sketchbot/hal/|sketchbot/config/|sketchbot/core/"
    "rt/motion:[a-z_]+\\.hpp$|sketchbot/motion/|sketchbot/config/|sketchbot/kinematics/|sketchbot/core/"
    "rt/include:sketchbot/rt/|sketchbot/motion/|sketchbot/config/|sketchbot/kinematics/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "rt/src:[a-z_]+\\.hpp$|sketchbot/rt/|sketchbot/motion/|sketchbot/config/|sketchbot/kinematics/|sketchbot/hal/[a-z_]+\\.hpp|sketchbot/core/"
    "vision:sketchbot/vision/|sketchbot/motion/|sketchbot/kinematics/|sketchbot/config/|sketchbot/core/|[a-z_]+\\.hpp$")

# Our name of a link item: sketchbot::x and sketchbot_x are x; anything else is not ours ("").
function(_sketchbot_layer_name item out)
  set(${out} "" PARENT_SCOPE)
  if(item MATCHES "^sketchbot::([a-z_]+)$")
    set(${out} "${CMAKE_MATCH_1}" PARENT_SCOPE)
  elseif(item MATCHES "^sketchbot_([a-z_]+)$")
    set(${out} "${CMAKE_MATCH_1}" PARENT_SCOPE)
  endif()
endfunction()

# Checks a links file (one "library: dep dep ..." per line) against SKETCHBOT_LAYERS; appends
# one message per forbidden link to the list `errors_var`.
function(sketchbot_layering_check_links links_file errors_var)
  set(errors ${${errors_var}})
  file(STRINGS "${links_file}" lines)
  foreach(line IN LISTS lines)
    if(NOT line MATCHES "^([a-z_]+):(.*)$")
      continue()
    endif()
    set(lib "${CMAKE_MATCH_1}")
    string(STRIP "${CMAKE_MATCH_2}" deps)
    separate_arguments(deps)
    set(allowed "")
    set(known FALSE)
    foreach(rule IN LISTS SKETCHBOT_LAYERS)
      if(rule MATCHES "^${lib}:(.*)$")
        set(known TRUE)
        separate_arguments(allowed NATIVE_COMMAND "${CMAKE_MATCH_1}")
      endif()
    endforeach()
    if(NOT known)
      list(APPEND errors "library '${lib}' is in no layer of SKETCHBOT_LAYERS (toolchain/cmake/SketchbotLayering.cmake)")
      continue()
    endif()
    foreach(dep IN LISTS deps)
      if(dep STREQUAL "defaults")
        continue()
      endif()
      if(NOT dep IN_LIST allowed)
        list(APPEND errors "library '${lib}' links '${dep}', which its layer may not use (docs/architecture.md)")
      endif()
    endforeach()
  endforeach()
  set(${errors_var} ${errors} PARENT_SCOPE)
endfunction()

# Checks every #include "..." under root/<folder> of SKETCHBOT_INCLUDE_RULES; appends one
# message per forbidden include (file:line: what) to the list `errors_var`.
function(sketchbot_layering_check_includes root errors_var)
  set(errors ${${errors_var}})
  foreach(rule IN LISTS SKETCHBOT_INCLUDE_RULES)
    string(FIND "${rule}" ":" colon)
    string(SUBSTRING "${rule}" 0 ${colon} folder)
    math(EXPR from "${colon} + 1")
    string(SUBSTRING "${rule}" ${from} -1 allowed)
    if(NOT IS_DIRECTORY "${root}/${folder}")
      continue()
    endif()
    file(GLOB_RECURSE files "${root}/${folder}/*.hpp" "${root}/${folder}/*.cpp")
    foreach(f IN LISTS files)
      file(RELATIVE_PATH rel "${root}" "${f}")
      file(STRINGS "${f}" lines REGEX "^[ \t]*#[ \t]*include[ \t]*\"")
      foreach(line IN LISTS lines)
        if(NOT line MATCHES "#[ \t]*include[ \t]*\"([^\"]+)\"")
          continue()
        endif()
        set(header "${CMAKE_MATCH_1}")
        if(NOT header MATCHES "^(${allowed})")
          list(APPEND errors "${rel}: includes \"${header}\", which ${folder}/ may not use (docs/architecture.md)")
        endif()
      endforeach()
    endforeach()
  endforeach()
  set(${errors_var} ${errors} PARENT_SCOPE)
endfunction()

# Configure time: writes <build>/layering-links.txt from the targets' direct link libraries
# and stops the configuration on a forbidden link.
function(sketchbot_check_layering)
  set(out "")
  foreach(rule IN LISTS SKETCHBOT_LAYERS)
    string(REGEX REPLACE ":.*$" "" lib "${rule}")
    if(NOT TARGET sketchbot_${lib})
      continue()
    endif()
    get_target_property(type sketchbot_${lib} TYPE)
    if(type STREQUAL "INTERFACE_LIBRARY")
      get_target_property(items sketchbot_${lib} INTERFACE_LINK_LIBRARIES)
    else()
      get_target_property(items sketchbot_${lib} LINK_LIBRARIES)
    endif()
    set(deps "")
    foreach(item IN LISTS items)
      _sketchbot_layer_name("${item}" name)
      if(name)
        list(APPEND deps "${name}")
      endif()
    endforeach()
    list(REMOVE_DUPLICATES deps)
    list(JOIN deps " " deps)
    string(APPEND out "${lib}: ${deps}\n")
  endforeach()
  set(links_file "${CMAKE_BINARY_DIR}/layering-links.txt")
  file(WRITE "${links_file}" "${out}")
  set(errors "")
  sketchbot_layering_check_links("${links_file}" errors)
  if(errors)
    list(JOIN errors "\n  " text)
    message(FATAL_ERROR "forbidden dependencies between our libraries:\n  ${text}")
  endif()
endfunction()
