sketchbot_library(
  NAME vision
  SOURCES src/image_io.cpp src/edges.cpp src/trace.cpp src/cleanup.cpp src/postman.cpp src/order.cpp
          src/prepare.cpp src/measures.cpp src/ink.cpp src/codecs.cpp src/svg_input.cpp src/svg_path.cpp src/tone.cpp src/streamlines.cpp src/salient.cpp
          src/faces.cpp src/tone_check.cpp
  DEPS sketchbot::opencv PNG::PNG JPEG::JPEG LibXml2::LibXml2 sketchbot::kinematics)
# The plan, its SVG, the time estimate and the run report: the motion library (rt/motion/).
sketchbot_library(NAME vision_plan SOURCES src/plan_output.cpp src/run_report.cpp src/run_log.cpp
                          src/svg_util.cpp src/plan_job.cpp src/plan_fit.cpp src/plan_report.cpp
                  DEPS sketchbot::vision sketchbot::motion)
