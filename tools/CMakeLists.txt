add_library(sketchbot_toolsupport STATIC common/cli_support.cpp)
target_include_directories(sketchbot_toolsupport PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sketchbot_toolsupport PUBLIC sketchbot::config PRIVATE sketchbot_defaults)

sketchbot_executable(NAME sketchd SOURCES sketchd.cpp DEPS sketchbot::rt)
sketchbot_executable(NAME sketch-kin SOURCES sketch_kin.cpp
                     DEPS sketchbot::kinematics sketchbot_toolsupport)
sketchbot_executable(NAME sketch-calibrate SOURCES sketch_calibrate.cpp
                     DEPS sketchbot::kinematics sketchbot_toolsupport)
sketchbot_executable(NAME sketch-sim SOURCES sketch_sim.cpp DEPS sketchbot::hal_backends
                     sketchbot_toolsupport)
sketchbot_executable(NAME sketch-jitter SOURCES sketch_jitter.cpp DEPS sketchbot::rt sketchbot_toolsupport)
if(SKETCHBOT_WITH_VISION)
  sketchbot_executable(NAME sketch-plan SOURCES sketch_plan.cpp
                       DEPS sketchbot::vision_plan sketchbot::config sketchbot_toolsupport)
  sketchbot_executable(NAME sketch-render SOURCES sketch_render.cpp
                       DEPS sketchbot::vision_plan sketchbot::config sketchbot_toolsupport)
endif()
