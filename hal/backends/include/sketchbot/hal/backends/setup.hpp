// A whole robot set-up: config/'s sections and the backend's own settings, read in one pass
// (docs/config-format.md). The settings side of the one place of the HAL that knows every
// backend (library hal_setup: the settings readers, none of the backends' I/O, so the offline
// tools link it alone); the factory that builds the backend is factory.hpp (hal_backends).
// Start-up code.
//
// Adding a backend: its settings struct and reader next to it (hal/<name>/<name>_settings.hpp,
// through config::SetupReader), one alternative in BackendSettings, one row in the type table
// of setup.cpp, one case in make_backend() (factory.cpp).
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/backends/cia402_arm.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/loopback/loopback_settings.hpp"
#include "sketchbot/hal/mock/mock_settings.hpp"
#include "sketchbot/hal/nao/nao_settings.hpp"
#include "sketchbot/hal/nao/sim/plant.hpp"
#include "sketchbot/hal/socketcan/socketcan_settings.hpp"

namespace sketchbot::hal::backends {

/// backend type socketcan: the arm on a CAN interface, and the simulated actuators its sim
/// blocks describe (for sketch-sim, which plays them on the interface; empty without blocks).
struct SocketCanSetup {
  socketcan::SocketCanSettings socketcan;
  std::vector<mit::sim::SimJoint> sim_joints;
};

/// The backend block of a set-up: one alternative per backend type, and the CiA 402 arm (type
/// loopback or socketcan with `protocol: cia402`; the MIT protocol is the default).
using BackendSettings = std::variant<loopback::LoopbackOptions, SocketCanSetup, nao::NaoSettings,
                                     mock::MockOptions, Cia402ArmOptions>;

struct Setup {
  config::RobotConfig robot;
  BackendSettings backend;
};

/// Reads `path` (messages name it as given); every error goes to `diag` with file:line:column,
/// and nothing of a half-read set-up is returned.
std::optional<Setup> load_setup(const std::string& path, config::Diagnostics& diag);
/// The same for YAML text; `diag.file()` names it.
std::optional<Setup> parse_setup(std::string_view yaml_text, config::Diagnostics& diag);

/// backend.type as the config spells it ("loopback", "socketcan", "nao", "mock").
std::string_view backend_type(const BackendSettings& b) noexcept;
/// One line describing the set-up (what `sketchd --check` prints).
std::string summary(const Setup& s);

/// The MIT arm of a CAN set-up (loopback, socketcan with protocol mit), or null.
const mit::MitBackendOptions* mit_options(const Setup& s) noexcept;
/// The simulated actuators of a CAN set-up (loopback; socketcan with sim blocks), or null.
const std::vector<mit::sim::SimJoint>* sim_joints(const Setup& s) noexcept;
/// Each joint's start angle where the set-up says one: a simulated joint's initial angle,
/// else its hold_rad; nullopt where neither is given.
std::vector<std::optional<double>> start_angles(const Setup& s);
/// The CiA 402 arm of a set-up (protocol cia402), or null.
const Cia402ArmOptions* cia402_options(const Setup& s) noexcept;

/// The table the NAO simulators put under the pen, from the set-up: the paper's plane (at its
/// centre, taken level) wherever the torso x is at least that of the table's edge towards the
/// robot (kTableEdgeMarginM before the drawing region). None when the calibration is given as
/// point pairs (no matrix to place it by).
std::optional<nao::sim::Table> nao_sim_table(const config::RobotConfig& cfg);

}  // namespace sketchbot::hal::backends
