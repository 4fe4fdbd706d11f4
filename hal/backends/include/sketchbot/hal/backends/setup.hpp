// A whole robot set-up: config/'s sections and the backend's own settings, read in one pass
// (docs/config-format.md). The settings side of the one place of the HAL that knows every
// backend (library hal_setup: the settings readers, none of the backends' I/O, so the offline
// tools link it alone); the factory that builds the backend is factory.hpp (hal_backends).
// Start-up code.
//
// Adding a backend: its settings struct and reader next to it (hal/<name>/<name>_settings.hpp,
// through config::SetupReader), one alternative in BackendSettings, its row (RowOf<T> in
// setup.cpp) and its factory row (MakeOf<T> in factory.cpp); docs/extending.md.
#pragma once

#include <memory>
#include <optional>
#include <span>
#include <string>
#include <string_view>
#include <variant>
#include <vector>

#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/config/setup_reader.hpp"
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

/// One backend in the registry: one row per alternative of BackendSettings (setup.cpp's
/// RowOf<T>; its factory is a row of factory.cpp). docs/extending.md.
struct BackendRow {
  std::string_view word;         ///< backend.type ("cia402": backend.protocol of two of them)
  std::string_view description;  ///< one line, for --help texts and the docs
  std::string_view example;      ///< a bundled set-up that uses it ("": none; the tests write one)
  BackendSettings (*read)(config::SetupReader&);   ///< null: reached through backend.protocol
  bool (*simulated_here)(const BackendSettings&);  ///< a simulation a virtual clock can step
  std::string (*detail)(const BackendSettings&);   ///< the summary's words in parentheses
  /// Where its joints start, where it says (a simulated joint's initial angle), over `out`.
  void (*start_angles)(const BackendSettings&, std::vector<std::optional<double>>& out);
};
/// Every row, in the order of BackendSettings' alternatives.
std::span<const BackendRow> backend_rows() noexcept;
/// The row of a set-up's backend.
const BackendRow& backend_row(const BackendSettings& b) noexcept;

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
