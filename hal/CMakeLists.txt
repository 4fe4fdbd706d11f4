# The hardware abstraction layer (docs/architecture.md):
#   core/        header-only vocabulary every layer may use: Result, SpscRing
#   include/     the interface: Backend, its status and command types, Clock  (sketchbot::hal)
#   can/         CAN frames, transports (SocketCAN, in process), candump logs, the MIT codec
#   sim/         simulated MIT-protocol actuators answering on a CAN bus
#   mit/         the MIT-protocol backend over any CAN transport
#   socketcan/, loopback/, mock/   one folder per backend
#   nao/         the NAO side: LoLA (V6) and DCM (V4/V5) backends, codecs, simulators
#   backends/    the factory: the one part of the HAL that knows the config
add_subdirectory(core)
sketchbot_library(NAME hal SOURCES src/backend.cpp src/clock.cpp DEPS sketchbot::core)
add_subdirectory(can)
add_subdirectory(sim)
add_subdirectory(mit)
add_subdirectory(socketcan)
add_subdirectory(loopback)
add_subdirectory(mock)
add_subdirectory(nao)
add_subdirectory(backends)
