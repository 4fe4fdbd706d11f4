# The programs' own tests: sketch-kin, sketch-calibrate (and its teach-in), sketch-sim,
# sketch-jitter and sketch-plan, run as processes; sketchd's parts and the shared tool code in
# their folders.
add_subdirectory(common)
add_subdirectory(sketchd)
sketchbot_test(NAME tools SOURCES sketch_kin_test.cpp sketch_calibrate_test.cpp
                                  sketch_calibrate_teach_test.cpp sketch_sim_test.cpp
                                  sketch_jitter_test.cpp sketch_calibrate_identify_test.cpp
               DEPS sketchbot::hal_backends sketchbot::motion Eigen3::Eigen
               NEEDS sketch-kin sketch-calibrate sketch-sim sketch-jitter sketch-lola-sim sketchd
               # `tools` is the teach-in (28 s on the real clock), tools_1… the rest.
               GROUPS SketchCalibrateTeach SketchKin SketchCalibrate SketchSim SketchJitter
                      SketchCalibrateIdentify)
# The host workflows at the robot (teach-in here; pause, resume, touch-off and dry run in
# tests/system): on the real clock; the cross builds' test presets leave them out (label
# workflow), the native and sanitizer builds run them.
set_tests_properties(tools PROPERTIES LABELS workflow)
# tools_5, identify: its signal test runs the loopback arm on the real clock, a workflow too.
set_tests_properties(tools_5 PROPERTIES LABELS workflow)
# sketch-calibrate identify's fits, on records with a known answer.
sketchbot_test(NAME identify_fit SOURCES identify_fit_test.cpp
               DEPS sketchbot_identify_fit sketchbot::hal_mit_sim)
if(SKETCHBOT_WITH_VISION)
  sketchbot_test(NAME sketch_plan SOURCES sketch_plan_test.cpp
                 DEPS sketchbot::vision_plan sketchbot::motion sketchbot::opencv_imgcodecs
                      sketchbot_toolsupport
                 NEEDS sketch-plan sketchd)
endif()
