# Stroke preparation: image input, tracing, clean-up, ordering, the modes, SVG, tone, and the
# plan job (vision/plan_job.hpp).
if(NOT SKETCHBOT_WITH_VISION)
  return()
endif()
sketchbot_test(
  NAME vision
  SOURCES image_io_test.cpp trace_test.cpp cleanup_test.cpp order_test.cpp prepare_test.cpp
          ink_test.cpp svg_input_test.cpp postman_test.cpp tone_test.cpp plan_job_test.cpp
          framing_test.cpp features_test.cpp
  DEPS sketchbot::vision sketchbot::vision_plan sketchbot::opencv_imgcodecs)
