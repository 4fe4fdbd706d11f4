sketchbot_library(
  NAME vision
  SOURCES src/image_io.cpp src/edges.cpp src/trace.cpp src/cleanup.cpp src/postman.cpp src/order.cpp
          src/prepare.cpp src/prepare_mode.cpp src/measures.cpp src/ink.cpp src/codecs.cpp src/svg_input.cpp src/svg_path.cpp src/tone.cpp src/streamlines.cpp src/salient.cpp
          src/faces.cpp src/faces_witness.cpp src/face_landmarks.cpp src/features.cpp src/glasses.cpp src/hair.cpp src/framing.cpp src/tone_check.cpp
  DEPS sketchbot::opencv PNG::PNG JPEG::JPEG LibXml2::LibXml2 sketchbot::kinematics)
# The landmark face finder: dlib (Debian's libdlib-dev; its model from libdlib-data, read at run
# time). Without it, portraits find faces with the cascades only (--face-finder cascades).
find_package(dlib CONFIG QUIET)
if(dlib_FOUND)
  target_link_libraries(sketchbot_vision PRIVATE dlib::dlib)
  set_property(SOURCE src/face_landmarks.cpp APPEND PROPERTY COMPILE_DEFINITIONS SKETCHBOT_HAVE_DLIB=1)
else()
  message(STATUS "vision: dlib not found (libdlib-dev): faces are found with the cascades only")
  set_property(SOURCE src/face_landmarks.cpp APPEND PROPERTY COMPILE_DEFINITIONS SKETCHBOT_HAVE_DLIB=0)
endif()
# The plan, its SVG, the time estimate and the run report: the motion library (rt/motion/).
sketchbot_library(NAME vision_plan SOURCES src/plan_output.cpp src/run_report.cpp src/run_log.cpp
                          src/svg_util.cpp src/plan_job.cpp src/plan_fit.cpp src/plan_frame.cpp src/plan_report.cpp src/plan_report_faces.cpp
                  DEPS sketchbot::vision sketchbot::motion)
