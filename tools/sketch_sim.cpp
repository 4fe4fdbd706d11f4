// sketch-sim: simulated MIT-protocol actuators on a real CAN interface (vcan0, can0).
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/recorder.hpp"
#include "sketchbot/hal/can/socketcan_transport.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::backends;

constexpr std::string_view kUsage =
    "usage: sketch-sim --iface IFACE --config FILE [--fault SPEC]... [--record LOG]\n"
    "                  [--duration S]\n"
    "\n"
    "Plays the set-up's joints as simulated MIT-protocol actuators on a CAN interface: each\n"
    "answers frames on its can_id (commands, enter/exit motor mode, zero) with a reply on its\n"
    "can_reply_id, and moves as its sim block says (motor + link model, docs/can.md). Whoever\n"
    "sends MIT commands on the interface drives them: the socketcan backend, python-can,\n"
    "cansend.\n"
    "\n"
    "  --iface IFACE   CAN interface (e.g. vcan0)\n"
    "  --config FILE   robot set-up; every joint needs can_id, actuator and sim blocks\n"
    "  --fault SPEC    inject a fault; SPEC is KIND[,joint=NAME][,after=N][,delay_ms=MS]\n"
    "                  KIND: silent, stuck, garbage, nan, late, wrong-id (need joint=) or\n"
    "                  bus-off (whole bus; delay_ms = restart after, 0 = never);\n"
    "                  after=N: from the joint's (bus-off: the sim's) N-th received frame on\n"
    "                  (default 0: at once); late: delay_ms = how late the replies are\n"
    "  --record LOG    write every frame seen and sent as a candump log\n"
    "  --duration S    stop after S seconds (default: run until SIGINT/SIGTERM)\n"
    "  --help          this text\n"
    "\n"
    "Prints 'sketch-sim: ready on IFACE (N actuators)' once it listens, and a summary when it\n"
    "stops. Exit codes: 0 stopped by signal or --duration, 1 bad config, interface or fault,\n"
    "2 usage error.\n";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "sketch-sim: %s (see --help)\n", msg.c_str());
  return 2;
}

Result<> parse_fault(const std::string& spec, const config::RobotConfig& cfg,
                     mit::sim::Fault& out) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  while (true) {
    const std::size_t comma = spec.find(',', start);
    parts.push_back(spec.substr(start, comma - start));
    if (comma == std::string::npos) break;
    start = comma + 1;
  }
  const std::string& kind = parts[0];
  static const std::pair<const char*, mit::sim::FaultKind> kKinds[] = {
      {"silent", mit::sim::FaultKind::silent},   {"stuck", mit::sim::FaultKind::stuck_encoder},
      {"garbage", mit::sim::FaultKind::garbage}, {"nan", mit::sim::FaultKind::nan},
      {"late", mit::sim::FaultKind::late},       {"wrong-id", mit::sim::FaultKind::wrong_id},
      {"bus-off", mit::sim::FaultKind::bus_off}};
  bool found = false;
  for (const auto& [name, k] : kKinds) {
    if (kind == name) {
      out.kind = k;
      found = true;
    }
  }
  if (!found) {
    return fail("--fault '" + spec + "': unknown kind '" + kind +
                "' (silent, stuck, garbage, nan, late, wrong-id, bus-off)");
  }
  out.joint = -1;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    const std::string key = parts[i].substr(0, eq);
    const std::string value = eq == std::string::npos ? "" : parts[i].substr(eq + 1);
    char* end = nullptr;
    if (key == "joint") {
      for (std::size_t j = 0; j < cfg.joints.size(); ++j) {
        if (cfg.joints[j].name == value) out.joint = static_cast<int>(j);
      }
      if (out.joint < 0) {
        return fail("--fault '" + spec + "': no joint named '" + value + "' in " + cfg.source_file);
      }
    } else if (key == "after") {
      const unsigned long long n = std::strtoull(value.c_str(), &end, 10);
      if (value.empty() || *end != '\0') {
        return fail("--fault '" + spec + "': after= needs a whole number of frames");
      }
      out.active.from = static_cast<std::int64_t>(n);
    } else if (key == "delay_ms") {
      const double ms = std::strtod(value.c_str(), &end);
      if (value.empty() || *end != '\0' || !(ms >= 0) || ms > 60000) {
        return fail("--fault '" + spec + "': delay_ms= needs milliseconds in [0, 60000]");
      }
      out.delay_ns = static_cast<std::int64_t>(ms * 1e6);
    } else {
      return fail("--fault '" + spec + "': unknown field '" + key + "' (joint, after, delay_ms)");
    }
  }
  if (out.kind != mit::sim::FaultKind::bus_off && out.joint < 0) {
    return fail("--fault '" + spec + "': " + kind + " needs joint=NAME");
  }
  return ok();
}

}  // namespace

int main(int argc, char** argv) {
  std::string iface, config_path, record;
  std::vector<std::string> fault_specs;
  double duration_s = 0;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    auto value = [&]() -> const char* { return i + 1 < argc ? argv[++i] : nullptr; };
    if (a == "--help" || a == "-h") {
      std::fwrite(kUsage.data(), 1, kUsage.size(), stdout);
      return 0;
    } else if (a == "--iface" || a == "--config" || a == "--fault" || a == "--record" ||
               a == "--duration") {
      const char* v = value();
      if (v == nullptr) return usage_error(a + " needs a value");
      if (a == "--iface") iface = v;
      if (a == "--config") config_path = v;
      if (a == "--fault") fault_specs.emplace_back(v);
      if (a == "--record") record = v;
      if (a == "--duration") {
        char* end = nullptr;
        duration_s = std::strtod(v, &end);
        if (*end != '\0' || !(duration_s > 0)) return usage_error("--duration needs seconds > 0");
      }
    } else {
      return usage_error("unknown argument '" + a + "'");
    }
  }
  if (iface.empty()) return usage_error("--iface is required");
  if (config_path.empty()) return usage_error("--config is required");

  auto setup = tools::load_setup_or_report(config_path);
  if (!setup) return 1;
  config::RobotConfig* cfg = &setup->robot;
  // The CAN backends' readers require every joint's can_id and actuator; the sim block is
  // what only sketch-sim needs.
  const std::vector<mit::sim::SimJoint>* simulated = hal::backends::sim_joints(*setup);
  if (simulated == nullptr) {
    std::fprintf(stderr, "%s: backend %.*s is not a CAN arm; sketch-sim plays CAN actuators\n",
                 config_path.c_str(),
                 static_cast<int>(hal::backends::backend_type(setup->backend).size()),
                 hal::backends::backend_type(setup->backend).data());
    return 1;
  }
  for (std::size_t i = 0; i < cfg->joints.size(); ++i) {
    const config::JointConfig& j = cfg->joints[i];
    bool has_sim = false;
    for (const mit::sim::SimJoint& s : *simulated) has_sim = has_sim || s.name == j.name;
    if (!has_sim) {
      std::fprintf(stderr, "%s:%d:%d: joints[%zu] (%s): sketch-sim needs its sim\n",
                   config_path.c_str(), j.mark.line, j.mark.column, i, j.name.c_str());
      return 1;
    }
  }
  std::vector<mit::sim::Fault> faults;
  for (const std::string& spec : fault_specs) {
    mit::sim::Fault f;
    if (Result<> r = parse_fault(spec, *cfg, f); !r) {
      std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
      return 1;
    }
    faults.push_back(f);
  }

  MonotonicClock clock;
  const auto* loopback = std::get_if<hal::loopback::LoopbackOptions>(&setup->backend);
  mit::sim::ActuatorSimulator simulator(*simulated, loopback ? loopback->sim_substep_s : 0.0005,
                                        clock);
  for (const mit::sim::Fault& f : faults) simulator.inject(f);
  can::SocketCanTransport socket;
  const auto filters = simulator.command_filters();
  if (Result<> r = socket.open(iface, filters, 0); !r.ok()) {
    std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
    return 1;
  }
  can::CandumpRecorder recorder;
  std::unique_ptr<can::RecordingTransport> recording;
  can::Transport* out = &socket;
  if (!record.empty()) {
    if (Result<> r = recorder.open(record, iface); !r.ok()) {
      std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
      return 1;
    }
    recording = std::make_unique<can::RecordingTransport>(socket, recorder, clock);
    out = recording.get();
  }
  simulator.connect(*out);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  std::printf("sketch-sim: ready on %s (%zu actuators)\n", iface.c_str(), cfg->joints.size());
  std::fflush(stdout);
  const std::int64_t t0 = clock.now_ns();
  const std::int64_t stop_at =
      duration_s > 0 ? t0 + static_cast<std::int64_t>(duration_s * 1e9) : 0;
  can::RxFrame rx;
  int rx_errors = 0;
  while (g_stop == 0 && (stop_at == 0 || clock.now_ns() < stop_at)) {
    const can::RxStatus s = out->receive(rx, 2'000'000);
    if (s == can::RxStatus::frame) {
      simulator.on_frame(rx);
    } else if (s == can::RxStatus::error && ++rx_errors > 100) {
      std::fprintf(stderr, "sketch-sim: %s: receive keeps failing (errno %d)\n", iface.c_str(),
                   socket.stats().last_errno);
      return 1;
    }
    simulator.poll();
  }
  if (!record.empty() && !recorder.close()) {
    std::fprintf(stderr, "sketch-sim: writing %s failed\n", record.c_str());
    return 1;
  }
  const mit::sim::SimCounters& c = simulator.counters();
  std::printf(
      "sketch-sim: stopped after %.1f s: %llu frames received (%llu commands, %llu special), "
      "%llu replies sent, %llu ignored, %llu send failures\n",
      static_cast<double>(clock.now_ns() - t0) * 1e-9, static_cast<unsigned long long>(c.frames),
      static_cast<unsigned long long>(c.commands), static_cast<unsigned long long>(c.specials),
      static_cast<unsigned long long>(c.replies), static_cast<unsigned long long>(c.ignored),
      static_cast<unsigned long long>(c.send_failures));
  for (std::size_t i = 0; i < simulator.joint_count(); ++i) {
    std::printf("  %-16s p %+.4f rad  v %+.4f rad/s  %s\n", simulator.joint(i).name.c_str(),
                simulator.model(i).position_rad(), simulator.model(i).velocity_rad_s(),
                simulator.motor_mode(i) ? "motor mode" : "off");
  }
  return 0;
}
