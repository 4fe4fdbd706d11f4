sketchbot_library(
  NAME config
  SOURCES src/diagnostics.cpp src/yaml_document.cpp src/yaml_reader.cpp src/robot_config.cpp
          src/setup_reader.cpp src/read_arm.cpp src/read_table.cpp src/read_loop.cpp
  DEPS sketchbot::kinematics
  PRIVATE_DEPS PkgConfig::YAML)
