# The binding to the real DCM (NAO V4/V5), compiled only with the NAOqi C++ SDK:
#   cmake -DSKETCHBOT_WITH_NAOQI=ON -DNAOQI_SDK=/path/to/naoqi-sdk-2.1.4.13-linux32 ...
# with the SDK's cross toolchain (docs/nao.md). Not built or tested without the SDK.
find_package(NAOqi REQUIRED)
add_library(sketchbot_hal_nao_naoqi STATIC src/naoqi_dcm_link.cpp)
target_include_directories(sketchbot_hal_nao_naoqi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sketchbot_hal_nao_naoqi PUBLIC sketchbot::hal_nao NAOqi::NAOqi
                      PRIVATE sketchbot_defaults)
set_target_properties(sketchbot_hal_nao_naoqi PROPERTIES POSITION_INDEPENDENT_CODE ON)
add_library(sketchbot::hal_nao_naoqi ALIAS sketchbot_hal_nao_naoqi)
