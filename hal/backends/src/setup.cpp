#include "sketchbot/hal/backends/setup.hpp"

#include <algorithm>
#include <cmath>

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

// backend.type: the word, and the reader of that backend's settings.
struct BackendType {
  std::string_view name;
  BackendSettings (*read)(config::SetupReader&);
};
constexpr BackendType kTypes[] = {
    {"loopback",
     [](config::SetupReader& s) -> BackendSettings {
       if (can_protocol(s) == CanProtocol::cia402) return read_cia402(s, true);
       return loopback::read_loopback_settings(s);
     }},
    {"socketcan",
     [](config::SetupReader& s) -> BackendSettings {
       if (can_protocol(s) == CanProtocol::cia402) return read_cia402(s, false);
       return read_socketcan(s);
     }},
    {"nao", [](config::SetupReader& s) -> BackendSettings { return nao::read_nao_settings(s); }},
    {"mock", [](config::SetupReader& s) -> BackendSettings { return mock::read_mock_settings(s); }},
};
// One row per backend type; the last alternative (the CiA 402 arm) is a protocol of two of them.
static_assert(std::size(kTypes) + 1 == std::variant_size_v<BackendSettings>);

// Whether the backend runs a simulation in this process (which a virtual clock can step).
bool simulated_here(const BackendSettings& b) {
  if (const auto* l = std::get_if<loopback::LoopbackOptions>(&b)) return l->bus == "inprocess";
  if (const auto* c = std::get_if<Cia402ArmOptions>(&b))
    return c->simulate && c->bus == "inprocess";
  if (const auto* n = std::get_if<nao::NaoSettings>(&b)) {
    return n->interface == nao::Interface::dcm && n->link == nao::DcmLinkKind::fake;
  }
  return std::holds_alternative<mock::MockOptions>(b);
}

std::optional<Setup> read(std::unique_ptr<config::SetupReader> reader) {
  if (!reader) return std::nullopt;
  config::SetupReader& setup = *reader;
  Setup out;
  std::size_t type = 0;  // a bad or missing type is reported; the block is read as loopback's
  if (config::MapReader* b = setup.backend()) {
    if (const config::Node* v = b->required("type")) {
      std::vector<config::Choice<std::size_t>> names;
      for (std::size_t i = 0; i < std::size(kTypes); ++i) names.push_back({kTypes[i].name, i});
      if (auto t = setup.reader().choice<std::size_t>(*v, b->path("type"), names)) type = *t;
    }
  }
  out.backend = kTypes[type].read(setup);
  auto robot = setup.finish();
  if (!robot) return std::nullopt;
  out.robot = std::move(*robot);
  if (out.robot.loop.clock == config::ClockMode::virtual_clock && !simulated_here(out.backend)) {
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

std::string_view backend_type(const BackendSettings& b) noexcept {
  if (const auto* c = std::get_if<Cia402ArmOptions>(&b)) return c->type;
  return kTypes[b.index()].name;
}

std::string summary(const Setup& s) {
  std::string backend(backend_type(s.backend));
  if (const auto* l = std::get_if<loopback::LoopbackOptions>(&s.backend)) {
    backend += " (" + l->bus + ")";
  } else if (const auto* c = std::get_if<SocketCanSetup>(&s.backend)) {
    backend += " (" + c->socketcan.interface + ")";
  } else if (const auto* n = std::get_if<nao::NaoSettings>(&s.backend)) {
    backend += " (" + std::string(nao::to_string(n->interface)) + ")";
  } else if (const auto* m = std::get_if<mock::MockOptions>(&s.backend)) {
    backend += m->hardware_pacing ? " (hardware-paced)" : " (ideal)";
  } else if (const auto* a = std::get_if<Cia402ArmOptions>(&s.backend)) {
    backend += std::string(" (cia402 ") +
               (a->drives.mode == canopen::Cia402Mode::csp ? "csp" : "cst") + ", " + a->bus + ")";
  }
  return config::summary(s.robot, backend);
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
  if (const Cia402ArmOptions* c = cia402_options(s)) {
    for (std::size_t i = 0;
         i < c->sim_drives.size() && i < c->drives.joints.size() && i < out.size(); ++i) {
      const canopen::Cia402JointSpec& j = c->drives.joints[i];
      out[i] = (c->sim_drives[i].initial_rad - j.offset_rad) / (j.direction * j.gear_ratio);
    }
    return out;
  }
  const mit::MitBackendOptions* mit = mit_options(s);
  const std::vector<mit::sim::SimJoint>* sims = sim_joints(s);
  if (mit == nullptr || sims == nullptr) return out;
  for (const mit::sim::SimJoint& sj : *sims) {
    for (std::size_t i = 0; i < mit->joints.size() && i < out.size(); ++i) {
      const mit::MitJointSpec& m = mit->joints[i];
      if (m.name != sj.name) continue;
      // Back through the transmission: actuator = direction·gear·joint + offset.
      out[i] = (sj.initial_position_rad - m.offset_rad) / (m.direction * m.gear_ratio);
    }
  }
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
