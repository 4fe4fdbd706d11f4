sketchbot_library(
  NAME kinematics
  SOURCES src/arm_model.cpp src/fk.cpp src/ik.cpp src/image_map.cpp src/calibration.cpp
          src/model_types.cpp
  DEPS sketchbot::core Eigen3::Eigen)
