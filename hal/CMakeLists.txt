# The hardware abstraction layer (docs/architecture.md):
#   core/        header-only vocabulary every layer may use: Result, SpscRing, Window, JSON
#   include/     the interface: Backend, its status and command types, Clock  (sketchbot::hal)
#   can/         CAN frames, transports (SocketCAN, in process), candump logs, bus load
#   mit/         the MIT protocol: its codec, the backend over any CAN transport, its settings,
#                and sim/, simulated MIT actuators answering on a CAN bus (as nao/ has sim/)
#   canopen/     CANopen (CiA 301) frames, an SDO client, the CiA 402 state machine and the
#                backend over any CAN transport, and sim/, simulated CiA 402 drives
#   socketcan/, loopback/, mock/   one folder per backend
#   nao/         the NAO side: LoLA (V6) and DCM (V4/V5) backends, codecs, simulators
#   backends/    the whole set-up and the factory: the one part of the HAL that knows every
#                backend
add_subdirectory(core)
sketchbot_library(NAME hal SOURCES src/backend.cpp src/clock.cpp DEPS sketchbot::core)
add_subdirectory(can)
add_subdirectory(mit)
add_subdirectory(canopen)
add_subdirectory(socketcan)
add_subdirectory(loopback)
add_subdirectory(mock)
add_subdirectory(nao)
add_subdirectory(backends)
