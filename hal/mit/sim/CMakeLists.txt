# Simulated MIT-protocol actuators (motor + link models) answering on a CAN bus.
sketchbot_library(NAME hal_mit_sim SOURCES src/actuator_model.cpp src/actuator_sim.cpp src/sim_settings.cpp
                  DEPS sketchbot::hal_mit sketchbot::config)
