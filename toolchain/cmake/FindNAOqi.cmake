# FindNAOqi: the NAOqi C++ SDK (2.1, NAO V4/V5), for the DCM binding (hal/nao/naoqi/).
#
#   NAOQI_SDK   the SDK's root (e.g. naoqi-sdk-2.1.4.13-linux32), as a CMake or environment
#               variable; its include/ and lib/ are searched
# Defines NAOqi_FOUND and the imported target NAOqi::NAOqi (alcommon, alproxies, alvalue,
# alerror, qi, qitype and the Boost libraries they were built with).
set(_naoqi_root "${NAOQI_SDK}")
if(NOT _naoqi_root AND DEFINED ENV{NAOQI_SDK})
  set(_naoqi_root "$ENV{NAOQI_SDK}")
endif()
find_path(NAOqi_INCLUDE_DIR alproxies/dcmproxy.h HINTS "${_naoqi_root}/include")
set(_naoqi_libs alcommon alproxies alvalue alerror qi qitype boost_system boost_thread
                boost_signals boost_filesystem boost_program_options)
set(NAOqi_LIBRARIES "")
set(_naoqi_missing "")
foreach(lib IN LISTS _naoqi_libs)
  find_library(NAOqi_${lib}_LIBRARY ${lib} HINTS "${_naoqi_root}/lib")
  if(NAOqi_${lib}_LIBRARY)
    list(APPEND NAOqi_LIBRARIES ${NAOqi_${lib}_LIBRARY})
  else()
    list(APPEND _naoqi_missing ${lib})
  endif()
endforeach()
list(JOIN _naoqi_missing ", " _naoqi_missing_text)
include(FindPackageHandleStandardArgs)
find_package_handle_standard_args(NAOqi REQUIRED_VARS NAOqi_INCLUDE_DIR NAOqi_LIBRARIES
                                  REASON_FAILURE_MESSAGE
                                  "set NAOQI_SDK to the NAOqi C++ SDK (missing: ${_naoqi_missing_text})")
if(NAOqi_FOUND AND NOT TARGET NAOqi::NAOqi)
  add_library(NAOqi::NAOqi INTERFACE IMPORTED)
  set_target_properties(NAOqi::NAOqi PROPERTIES INTERFACE_INCLUDE_DIRECTORIES "${NAOqi_INCLUDE_DIR}"
                                                INTERFACE_LINK_LIBRARIES "${NAOqi_LIBRARIES}")
endif()
