#include "sketchbot/hal/backends/setup.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <utility>

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/canopen/cia402_settings.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim_settings.hpp"

namespace sketchbot::hal::backends {
namespace {

BackendSettings read_socketcan(config::SetupReader& setup) {
  SocketCanSetup s;
  s.socketcan = socketcan::read_socketcan_settings(setup);
  s.sim_joints =
      loopback::sim_joints(setup.config(), s.socketcan.can.mit, mit::sim::read_sim_blocks(setup));
  return s;
}

// The CiA 402 arm on the loopback (simulated drives) or socketcan backend.
BackendSettings read_cia402(config::SetupReader& setup, bool loopback) {
  Cia402ArmOptions a;
  a.type = loopback ? "loopback" : "socketcan";
  a.simulate = loopback;
  if (config::MapReader* b = setup.backend()) {
    const std::string_view key = loopback ? "bus" : "interface";
    if (const config::Node* v =
            b->string(key, a.bus, loopback ? config::Need::optional : config::Need::required)) {
      mit::check_ifname(setup.reader(), *v, b->path(key), a.bus);
    }
    if (loopback) b->number_above("sim_substep_s", a.sim_substep_s, 0.0, 0.01);
  }
  canopen::Cia402ArmSettings c = canopen::read_cia402_settings(setup, a.type);
  const auto blocks = mit::sim::read_sim_blocks(setup);
  if (loopback) {
    for (std::size_t i = 0; i < blocks.size(); ++i) {
      if (blocks[i]) continue;
      setup.diag().error(setup.config().joints[i].mark,
                         config::Reader::item_path("joints", i) +
                             ": backend loopback simulates every drive; give its 'sim' block");
    }
    a.faults = canopen::sim::read_drive_faults(setup);
  }
  a.sim_drives = canopen::sim::drive_specs(setup.config(), c.drives, blocks);
  a.drives = std::move(c.drives);
  a.record_candump = std::move(c.record_candump);
  return a;
}

// backend.protocol of the CAN backends.
enum class CanProtocol : std::uint8_t { mit, cia402 };
constexpr config::Choice<CanProtocol> kProtocols[] = {{"mit", CanProtocol::mit},
                                                      {"cia402", CanProtocol::cia402}};

CanProtocol can_protocol(config::SetupReader& setup) {
  CanProtocol p = CanProtocol::mit;
  if (config::MapReader* b = setup.backend()) b->choice<CanProtocol>("protocol", p, kProtocols);
  return p;
}

// The MIT arm's start angles: each simulated actuator's initial angle, back through the
// joint's transmission (actuator = direction·gear·joint + offset).
void mit_start(const mit::MitBackendOptions& mit, const std::vector<mit::sim::SimJoint>& sims,
               std::vector<std::optional<double>>& out) {
  for (const mit::sim::SimJoint& sj : sims) {
    for (std::size_t i = 0; i < mit.joints.size() && i < out.size(); ++i) {
      const mit::MitJointSpec& m = mit.joints[i];
      if (m.name != sj.name) continue;
      out[i] = (sj.initial_position_rad - m.offset_rad) / (m.direction * m.gear_ratio);
    }
  }
}

// One row per alternative of BackendSettings: RowOf<T>. A backend without its row does not
// compile (kRows is built from the variant's alternatives).
template <class T>
struct RowOf;

template <>
struct RowOf<loopback::LoopbackOptions> {
  using T = loopback::LoopbackOptions;
  static constexpr std::string_view word = "loopback";
  static constexpr std::string_view description =
      "the MIT arm against simulated actuators, in process (lock-step) or on a CAN interface";
  static constexpr std::string_view example = "config/loopback.yaml";
  static BackendSettings read(config::SetupReader& s) {
    if (can_protocol(s) == CanProtocol::cia402) return read_cia402(s, true);
    return loopback::read_loopback_settings(s);
  }
  static bool simulated_here(const T& l) { return l.bus == "inprocess"; }
  static std::string detail(const T& l) { return l.bus; }
  static void start(const T& l, std::vector<std::optional<double>>& out) {
    mit_start(l.mit, l.sim_joints, out);
  }
};

template <>
struct RowOf<SocketCanSetup> {
  using T = SocketCanSetup;
  static constexpr std::string_view word = "socketcan";
  static constexpr std::string_view description =
      "the MIT arm on a SocketCAN interface (its sim blocks for sketch-sim to play)";
  static constexpr std::string_view example = "config/can-arm.yaml";
  static BackendSettings read(config::SetupReader& s) {
    if (can_protocol(s) == CanProtocol::cia402) return read_cia402(s, false);
    return read_socketcan(s);
  }
  static bool simulated_here(const T&) { return false; }
  static std::string detail(const T& c) { return c.socketcan.interface; }
  static void start(const T& c, std::vector<std::optional<double>>& out) {
    mit_start(c.socketcan.can.mit, c.sim_joints, out);
  }
};

template <>
struct RowOf<nao::NaoSettings> {
  using T = nao::NaoSettings;
  static constexpr std::string_view word = "nao";
  static constexpr std::string_view description =
      "a NAO's right arm over LoLA (V6) or the DCM (V4/V5; NAOqi or the DCM fake)";
  static constexpr std::string_view example = "config/nao-v6.yaml";
  static BackendSettings read(config::SetupReader& s) { return nao::read_nao_settings(s); }
  static bool simulated_here(const T& n) {
    return n.interface == nao::Interface::dcm && n.link == nao::DcmLinkKind::fake;
  }
  static std::string detail(const T& n) { return std::string(nao::to_string(n.interface)); }
  static void start(const T&, std::vector<std::optional<double>>&) {}
};

template <>
struct RowOf<mock::MockOptions> {
  using T = mock::MockOptions;
  static constexpr std::string_view word = "mock";
  static constexpr std::string_view description =
      "ideal actuators with scheduled delays, dropped replies and faults";
  static constexpr std::string_view example = "";
  static BackendSettings read(config::SetupReader& s) { return mock::read_mock_settings(s); }
  static bool simulated_here(const T&) { return true; }
  static std::string detail(const T& m) { return m.hardware_pacing ? "hardware-paced" : "ideal"; }
  static void start(const T&, std::vector<std::optional<double>>&) {}
};

template <>
struct RowOf<Cia402ArmOptions> {
  using T = Cia402ArmOptions;
  static constexpr std::string_view word = "cia402";  // a protocol of loopback and socketcan
  static constexpr std::string_view description =
      "CiA 402 drives (CSP or CST) on the loopback bus (simulated drives) or a SocketCAN "
      "interface: backend.protocol cia402";
  static constexpr std::string_view example = "config/cia402-loopback.yaml";
  static constexpr BackendSettings (*read)(config::SetupReader&) = nullptr;  // by protocol
  static bool simulated_here(const T& c) { return c.simulate && c.bus == "inprocess"; }
  static std::string detail(const T& a) {
    return std::string("cia402 ") + (a.drives.mode == canopen::Cia402Mode::csp ? "csp" : "cst") +
           ", " + a.bus;
  }
  static void start(const T& c, std::vector<std::optional<double>>& out) {
    for (std::size_t i = 0; i < c.sim_drives.size() && i < c.drives.joints.size() && i < out.size();
         ++i) {
      const canopen::Cia402JointSpec& j = c.drives.joints[i];
      out[i] = (c.sim_drives[i].initial_rad - j.offset_rad) / (j.direction * j.gear_ratio);
    }
  }
};

template <class T>
BackendRow row_of() {
  using R = RowOf<T>;
  return BackendRow{R::word,
                    R::description,
                    R::example,
                    R::read,
                    [](const BackendSettings& b) { return R::simulated_here(std::get<T>(b)); },
                    [](const BackendSettings& b) { return R::detail(std::get<T>(b)); },
                    [](const BackendSettings& b, std::vector<std::optional<double>>& out) {
                      R::start(std::get<T>(b), out);
                    }};
}

template <std::size_t... I>
std::array<BackendRow, sizeof...(I)> rows_of(std::index_sequence<I...>) {
  return {row_of<std::variant_alternative_t<I, BackendSettings>>()...};
}

const std::array<BackendRow, std::variant_size_v<BackendSettings>> kRows =
    rows_of(std::make_index_sequence<std::variant_size_v<BackendSettings>>{});

std::optional<Setup> read(std::unique_ptr<config::SetupReader> reader) {
  if (!reader) return std::nullopt;
  config::SetupReader& setup = *reader;
  Setup out;
  std::size_t type = 0;  // a bad or missing type is reported; the block is read as loopback's
  if (config::MapReader* b = setup.backend()) {
    if (const config::Node* v = b->required("type")) {
      std::vector<config::Choice<std::size_t>> names;
      for (std::size_t i = 0; i < kRows.size(); ++i)
        if (kRows[i].read != nullptr) names.push_back({kRows[i].word, i});
      if (auto t = setup.reader().choice<std::size_t>(*v, b->path("type"), names)) type = *t;
    }
  }
  out.backend = kRows[type].read(setup);
  auto robot = setup.finish();
  if (!robot) return std::nullopt;
  out.robot = std::move(*robot);
  if (out.robot.loop.clock == config::ClockMode::virtual_clock &&
      !backend_row(out.backend).simulated_here(out.backend)) {
    setup.diag().error(out.robot.loop.clock_mark,
                       "loop.clock: 'virtual' needs a simulation in this process: the loopback "
                       "backend (either protocol) on the in-process bus, the mock backend, or "
                       "nao/dcm with the DCM fake");
    return std::nullopt;
  }
  return out;
}

}  // namespace

std::optional<Setup> load_setup(const std::string& path, config::Diagnostics& diag) {
  return read(config::SetupReader::load(path, diag));
}

std::optional<Setup> parse_setup(std::string_view yaml_text, config::Diagnostics& diag) {
  return read(config::SetupReader::parse(yaml_text, diag));
}

std::span<const BackendRow> backend_rows() noexcept {
  return kRows;
}

const BackendRow& backend_row(const BackendSettings& b) noexcept {
  return kRows[b.index()];
}

std::string_view backend_type(const BackendSettings& b) noexcept {
  if (const auto* c = std::get_if<Cia402ArmOptions>(&b)) return c->type;
  return backend_row(b).word;
}

std::string summary(const Setup& s) {
  return config::summary(s.robot, std::string(backend_type(s.backend)) + " (" +
                                      backend_row(s.backend).detail(s.backend) + ")");
}

const mit::MitBackendOptions* mit_options(const Setup& s) noexcept {
  if (const auto* l = std::get_if<loopback::LoopbackOptions>(&s.backend)) return &l->mit;
  if (const auto* c = std::get_if<SocketCanSetup>(&s.backend)) return &c->socketcan.can.mit;
  return nullptr;
}

const Cia402ArmOptions* cia402_options(const Setup& s) noexcept {
  return std::get_if<Cia402ArmOptions>(&s.backend);
}

const std::vector<mit::sim::SimJoint>* sim_joints(const Setup& s) noexcept {
  if (const auto* l = std::get_if<loopback::LoopbackOptions>(&s.backend)) return &l->sim_joints;
  if (const auto* c = std::get_if<SocketCanSetup>(&s.backend)) return &c->sim_joints;
  return nullptr;
}

std::vector<std::optional<double>> start_angles(const Setup& s) {
  std::vector<std::optional<double>> out;
  for (const config::JointConfig& j : s.robot.joints) out.push_back(j.hold_rad);
  backend_row(s.backend).start_angles(s.backend, out);
  return out;
}

std::optional<nao::sim::Table> nao_sim_table(const config::RobotConfig& cfg) {
  if (!cfg.calibration.table_to_robot) return std::nullopt;
  const auto& m = *cfg.calibration.table_to_robot;
  auto robot = [&](double x, double y, double z) {
    std::array<double, 3> p{};
    for (std::size_t r = 0; r < 3; ++r) p[r] = m[r][0] * x + m[r][1] * y + m[r][2] * z + m[r][3];
    return p;
  };
  const config::TableConfig& t = cfg.table;
  const double cx = (t.x_min_m + t.x_max_m) / 2, cy = (t.y_min_m + t.y_max_m) / 2;
  nao::sim::Table table;
  table.present = true;
  table.z_m = robot(cx, cy, t.drawing_height_m)[2];
  table.edge_x_m = robot(cx, t.y_min_m - config::kTableEdgeMarginM, t.drawing_height_m)[0];
  return table;
}

}  // namespace sketchbot::hal::backends
