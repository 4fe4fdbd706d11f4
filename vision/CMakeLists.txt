sketchbot_library(
  NAME vision
  SOURCES src/image_io.cpp src/edges.cpp src/trace.cpp src/cleanup.cpp src/order.cpp
          src/prepare.cpp
  DEPS sketchbot::opencv sketchbot::kinematics sketchbot::config)
# The plan, its SVG and the time estimate: the stroke plan format and timed path of rt/.
sketchbot_library(NAME vision_plan SOURCES src/plan_output.cpp src/run_report.cpp
                          src/svg_util.cpp
                  DEPS sketchbot::vision sketchbot::motion)
