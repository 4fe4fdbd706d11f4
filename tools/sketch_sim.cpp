// sketch-sim: simulated CAN actuators on a real CAN interface (vcan0, can0): MIT-protocol
// actuators or CiA 402 drives, as the set-up's backend.protocol says.
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "sketch_sim_faults.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/recorder.hpp"
#include "sketchbot/hal/can/socketcan_transport.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::mit;
using namespace sketchbot::hal::loopback;
using namespace sketchbot::hal::backends;
using sketchbot::tools::parse_drive_fault;
using sketchbot::tools::parse_fault;

constexpr const char* kHead =
    "usage: sketch-sim --iface IFACE --config FILE [--protocol mit|cia402] [--fault SPEC]...\n"
    "                  [--record LOG] [--duration S] [--priority P] [--lock-memory]\n"
    "\n"
    "Plays the set-up's joints as simulated actuators on a CAN interface, each moving as its\n"
    "sim block says (motor + link model, docs/can.md), in the protocol of the set-up's\n"
    "backend.protocol (--protocol must agree when given):\n"
    "  mit     MIT-protocol actuators: each answers frames on its can_id (commands, enter/exit\n"
    "          motor mode, zero) with a reply on its can_reply_id\n"
    "  cia402  CiA 402 drives at the joints' node_ids: NMT, SDO server, PDOs, SYNC, heartbeat\n"
    "          producer and consumer, EMCY; each quick-stops on its own when the host's\n"
    "          heartbeat stops (docs/can.md)\n"
    "Whoever speaks that protocol on the interface drives them: the socketcan backend,\n"
    "python-can, cansend.\n"
    "\n"
    "\n";

constexpr const char* kTail =
    "\n"
    "Prints 'sketch-sim: ready on IFACE (N actuators)' (cia402: N drives) once it listens, and\n"
    "a summary when it stops; for each drive, when it left Operation enabled and how long after\n"
    "the host's last heartbeat.\n"
    "Exit codes: 0 stopped by signal or --duration, 1 bad config, interface or fault, 2 usage\n"
    "error.\n";

volatile std::sig_atomic_t g_stop = 0;
void on_signal(int) {
  g_stop = 1;
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "sketch-sim: %s\n", msg.c_str());
  return 2;
}

struct Options {
  std::string iface, record;
  double duration_s = 0;
};
struct Served {
  double seconds = 0;
};

// Opens the interface, serves frames to `sim` until a signal or the duration, and writes the
// candump log. The simulator's clock is a MonotonicClock.
template <class Sim>
int serve(Sim& sim, const std::vector<can::Filter>& filters, const std::string& what,
          const Options& o, Served& served) {
  MonotonicClock clock;
  can::SocketCanTransport socket;
  if (Result<> r = socket.open(o.iface, filters, 0); !r.ok()) {
    std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
    return 1;
  }
  can::CandumpRecorder recorder;
  std::unique_ptr<can::RecordingTransport> recording;
  can::Transport* out = &socket;
  if (!o.record.empty()) {
    if (Result<> r = recorder.open(o.record, o.iface); !r.ok()) {
      std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
      return 1;
    }
    recording = std::make_unique<can::RecordingTransport>(socket, recorder, clock);
    out = recording.get();
  }
  sim.connect(*out);

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);

  const std::int64_t t0 = clock.now_ns();
  const std::int64_t stop_at =
      o.duration_s > 0 ? t0 + static_cast<std::int64_t>(o.duration_s * 1e9) : 0;
  can::RxFrame rx;
  int rx_errors = 0;
  bool ready = false;
  while (g_stop == 0 && (stop_at == 0 || clock.now_ns() < stop_at)) {
    if (!ready) {
      // Listening now; for drives, the power comes on (their boot-up goes out).
      if constexpr (requires { sim.power_on(); }) sim.power_on();
      std::printf("sketch-sim: ready on %s (%s)\n", o.iface.c_str(), what.c_str());
      std::fflush(stdout);
      ready = true;
    }
    // 1 ms: the drives' timers (heartbeats, their guard) run at least this often.
    const can::RxStatus s = out->receive(rx, 1'000'000);
    if (s == can::RxStatus::frame) {
      sim.on_frame(rx);
    } else if (s == can::RxStatus::error && ++rx_errors > 100) {
      std::fprintf(stderr, "sketch-sim: %s: receive keeps failing (errno %d)\n", o.iface.c_str(),
                   socket.stats().last_errno);
      return 1;
    }
    sim.poll();
  }
  if (!o.record.empty() && !recorder.close()) {
    std::fprintf(stderr, "sketch-sim: writing %s failed\n", o.record.c_str());
    return 1;
  }
  served.seconds = static_cast<double>(clock.now_ns() - t0) * 1e-9;
  return 0;
}

int run_mit(const Setup& setup, const std::string& config_path,
            const std::vector<std::string>& fault_specs, const Options& o) {
  const config::RobotConfig* cfg = &setup.robot;
  // The CAN backends' readers require every joint's can_id and actuator; the sim block is
  // what only sketch-sim needs.
  const std::vector<mit::sim::SimJoint>* simulated = hal::backends::sim_joints(setup);
  if (simulated == nullptr) {
    std::fprintf(stderr, "%s: backend %.*s is not a CAN arm; sketch-sim plays CAN actuators\n",
                 config_path.c_str(),
                 static_cast<int>(hal::backends::backend_type(setup.backend).size()),
                 hal::backends::backend_type(setup.backend).data());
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

  MonotonicClock clock;  // the simulator's: CLOCK_MONOTONIC, the time line serve() keeps
  const auto* loopback = std::get_if<hal::loopback::LoopbackOptions>(&setup.backend);
  mit::sim::ActuatorSimulator simulator(*simulated, loopback ? loopback->sim_substep_s : 0.0005,
                                        clock);
  for (const mit::sim::Fault& f : faults) simulator.inject(f);
  Served served;
  if (const int rc = serve(simulator, simulator.command_filters(),
                           std::to_string(simulator.joint_count()) + " actuators", o, served);
      rc != 0)
    return rc;
  const mit::sim::SimCounters& c = simulator.counters();
  std::printf(
      "sketch-sim: stopped after %.1f s: %llu frames received (%llu commands, %llu special), "
      "%llu replies sent, %llu ignored, %llu send failures\n",
      served.seconds, static_cast<unsigned long long>(c.frames),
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

int run_cia402(const Setup& setup, const std::string& config_path,
               const std::vector<std::string>& fault_specs, const Options& o) {
  const hal::backends::Cia402ArmOptions& arm = *hal::backends::cia402_options(setup);
  if (arm.sim_drives.size() != setup.robot.joints.size()) {
    std::fprintf(stderr, "%s: sketch-sim needs a sim block for every joint to play its drive\n",
                 config_path.c_str());
    return 1;
  }
  MonotonicClock clock;  // the simulator's: CLOCK_MONOTONIC, the time line serve() keeps
  const auto* loopback = std::get_if<hal::backends::Cia402ArmOptions>(&setup.backend);
  canopen::sim::DriveSimulator sim(arm.sim_drives, loopback ? loopback->sim_substep_s : 0.0005,
                                   clock);
  for (const std::string& spec : fault_specs) {
    canopen::sim::Fault f;
    if (Result<> r = parse_drive_fault(spec, setup.robot, f); !r) {
      std::fprintf(stderr, "sketch-sim: %s\n", r.error().c_str());
      return 1;
    }
    sim.inject(f);
  }
  Served served;
  if (const int rc =
          serve(sim, sim.filters(), std::to_string(sim.drive_count()) + " drives", o, served);
      rc != 0)
    return rc;
  std::printf("sketch-sim: stopped after %.1f s\n", served.seconds);
  for (std::size_t i = 0; i < sim.drive_count(); ++i) {
    const canopen::sim::DriveRecord& r = sim.record(i);
    std::printf("  %-16s node %u: %s, %s; %llu SYNC, %llu SDO, %llu EMCY, %llu host heartbeats",
                sim.spec(i).name.c_str(), sim.spec(i).node, canopen::to_string(sim.state(i)),
                canopen::to_string(sim.nmt(i)), static_cast<unsigned long long>(r.syncs),
                static_cast<unsigned long long>(r.sdo_requests),
                static_cast<unsigned long long>(r.emcy_sent),
                static_cast<unsigned long long>(r.host_heartbeats));
    if (r.last_host_heartbeat_ns >= 0) {
      std::printf(" (the last %.3f s before the end)",
                  static_cast<double>(clock.now_ns() - r.last_host_heartbeat_ns) * 1e-9);
    }
    std::printf("; p %+.4f rad", sim.model(i).position_rad());
    if (r.left_enabled_at_ns >= 0) {
      std::printf("; left Operation enabled (%s)", r.left_because);
      if (r.last_host_heartbeat_ns >= 0) {
        std::printf(" %.1f ms after the host's last heartbeat",
                    static_cast<double>(r.left_enabled_at_ns - r.last_host_heartbeat_ns) * 1e-6);
      }
    }
    std::printf("\n");
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  std::string iface, config_path, record, protocol;
  std::vector<std::string> fault_specs;
  double duration_s = 0;
  int priority = 0;
  bool lock_memory = false, help = false;
  tools::Flags flags(kHead, kTail);
  flags.add("--iface", "IFACE", "CAN interface (e.g. vcan0)", tools::text(iface, "an interface"))
      .add("--config", "FILE", "robot set-up; every joint needs its ids and a sim block",
           tools::text(config_path))
      .add("--protocol", "P", "mit or cia402 (default: the set-up's)",
           tools::choice(protocol, {{"mit", std::string("mit")}, {"cia402", std::string("cia402")}},
                         "mit or cia402"))
      .add("--fault", "SPEC",
           "inject a fault; SPEC is KIND[,joint=NAME][,after=N][,delay_ms=MS][,code=HEX]. mit "
           "KIND: silent, stuck, garbage, nan, late, wrong-id (need joint=) or bus-off (whole "
           "bus; delay_ms = restart after, 0 = never); cia402 KIND (need joint=): emcy (code=, "
           "default 4310), blocked, silent, no-sdo-reply, late-boot (delay_ms), boot-in-fault; "
           "after=N: from the joint's (bus-off: the sim's) N-th received frame on (default 0: at "
           "once); late: delay_ms = how late the replies are",
           [&fault_specs](std::string_view v) -> Result<> {
             if (v.empty()) return fail("a fault SPEC");
             fault_specs.emplace_back(v);
             return ok();
           })
      .add("--record", "LOG", "write every frame seen and sent as a candump log",
           tools::text(record))
      .add("--duration", "S", "stop after S seconds (default: run until SIGINT/SIGTERM)",
           tools::number(duration_s, 1e-9, 1e9, "seconds > 0"))
      .add("--priority", "P",
           "keep the simulated time at SCHED_FIFO priority P (1..99; 0, the default: normal "
           "scheduling), as a robot's own side runs (root or CAP_SYS_NICE; else a warning)",
           tools::integer(priority, 0, 99))
      .on("--lock-memory", "lock the simulator's memory (mlockall)", lock_memory)
      .on("-h, --help", "this text", help);
  if (const int rc = tools::read_command_line(flags, {argv + 1, argv + argc}, help, tools::no_words,
                                              "sketch-sim");
      rc >= 0)
    return rc;
  if (iface.empty()) return usage_error("--iface is required (see --help)");
  if (config_path.empty()) return usage_error("--config is required (see --help)");

  auto setup = tools::load_setup_or_report(config_path);
  if (!setup) return 1;
  const bool cia402 = hal::backends::cia402_options(*setup) != nullptr;
  if (!protocol.empty() && (protocol == "cia402") != cia402) {
    std::fprintf(stderr,
                 "%s: backend.protocol is %s; --protocol %s would play drives nobody talks to\n",
                 config_path.c_str(), cia402 ? "cia402" : "mit", protocol.c_str());
    return 1;
  }
  tools::apply_simulator_realtime("sketch-sim", priority, lock_memory);
  const Options o{iface, record, duration_s};
  return cia402 ? run_cia402(*setup, config_path, fault_specs, o)
                : run_mit(*setup, config_path, fault_specs, o);
}
