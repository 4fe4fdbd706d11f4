# The NAO simulators: the body plant, LoLA's server side (sketch-lola-sim) and the DCM fake.
sketchbot_library(NAME hal_nao_sim SOURCES src/plant.cpp src/lola_server.cpp src/dcm_fake.cpp
                  DEPS sketchbot::hal_nao Eigen3::Eigen)
