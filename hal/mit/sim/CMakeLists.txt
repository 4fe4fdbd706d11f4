# Simulated MIT-protocol actuators (motor + link models) answering on a CAN bus.
sketchbot_library(NAME hal_mit_sim_settings SOURCES src/sim_settings.cpp
                  DEPS sketchbot::hal_mit_settings HEADERS_OF hal_mit_sim hal_mit hal_can)
sketchbot_library(NAME hal_mit_sim SOURCES src/actuator_model.cpp src/actuator_sim.cpp
                  DEPS sketchbot::hal_mit sketchbot::config sketchbot::hal_mit_sim_settings)
