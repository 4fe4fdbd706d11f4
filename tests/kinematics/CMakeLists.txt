# FK, IK, the arm models, the image→table map and the calibration, against independent references.
sketchbot_test(
  NAME kinematics
  SOURCES fk_test.cpp ik_test.cpp arm_model_test.cpp image_map_test.cpp calibration_test.cpp
          alloc_test.cpp
  DEPS sketchbot::kinematics sketchbot::motion sketchbot::hal_backends sketchbot_test_alloc)
