# Simulated CiA 402 drives answering on a CAN bus. The motor + link model is the MIT side's
# (hal/mit/sim/actuator_model.hpp): one model of a joint, two protocols in front of it.
sketchbot_library(NAME hal_canopen_sim_settings SOURCES src/drive_sim_settings.cpp
                  DEPS sketchbot::hal_canopen_settings sketchbot::hal_mit_sim_settings
                  HEADERS_OF hal_canopen_sim hal_canopen hal_mit_sim hal_mit hal_can)
sketchbot_library(NAME hal_canopen_sim SOURCES src/drive_sim.cpp src/drive_sim_pdo.cpp src/drive_sim_sdo.cpp
                  DEPS sketchbot::hal_canopen sketchbot::hal_mit_sim sketchbot::config
                       sketchbot::hal_canopen_sim_settings)
