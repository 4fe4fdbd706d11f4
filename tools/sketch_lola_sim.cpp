// sketch-lola-sim: LoLA's side of the socket for a simulated NAO V6 (docs/nao.md).
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "common/cli_support.hpp"
#include "sketchbot/core/hand_guide.hpp"
#include "sketchbot/hal/nao/joints.hpp"
#include "sketchbot/hal/nao/sim/lola_server.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::hal::nao;

constexpr std::string_view kUsage =
    "usage: sketch-lola-sim [--socket PATH] [--config FILE] [--no-table] [--pen-mass KG]\n"
    "                       [--table-offset M] [--hand-guide SCRIPT.csv [--hand-noise RAD]]\n"
    "                       [--initial JOINT=RAD]...\n"
    "                       [--late-policy hold|limp] [--fault SPEC]... [--delay-cycles N]\n"
    "                       [--time-constant S] [--record CSV] [--stats JSON]\n"
    "                       [--packets N] [--duration S] [--once]\n"
    "                       [--priority P] [--lock-memory]\n"
    "\n"
    "Serves a LoLA socket for a simulated NAO V6: an exact 896-byte msgpack sensor map every\n"
    "12 ms on an absolute timer, and the client's replies read as a msgpack stream (split and\n"
    "concatenated maps are legal; the last value of a key wins) driving 25 simulated joint\n"
    "servos (lag, speed limits, stiffness). sketchd with backend nao/lola draws against it.\n"
    "\n"
    "  --socket PATH        the socket to serve (default /tmp/robocup)\n"
    "  --config FILE        start the set-up's joints at its safety.rest_pose (else hold_rad), "
    "put\n"
    "                       the set-up's table under the pen (its paper plane, from the\n"
    "                       calibration; the pen tip cannot pass it)\n"
    "  --no-table           no table, even with --config\n"
    "  --hand-guide F       a hand moves the joints along the script F (t_s,<joint>,... in\n"
    "                       radians; docs/robot-setup.md), whatever the servos do: teach-in\n"
    "                       calibration (sketch-calibrate teach) without a person\n"
    "  --hand-noise RAD     white noise on the guided joints (default 0)\n"
    "  --table-offset M     the table this much higher (metres; negative: lower) than the\n"
    "                       set-up's table.drawing_height_m says: what sketchd --touch-off finds\n"
    "  --pen-mass KG        the pen at the tool point (default 0.010)\n"
    "  --initial J=RAD      start joint J (a NAO name) at RAD\n"
    "  --late-policy P      a cycle without a reply: hold the last command (default) or limp\n"
    "  --fault SPEC         KIND[,key=value]...:\n"
    "                         drop,from=N[,count=M]        packets not sent (count 0 = all)\n"
    "                         late,from=N,ms=X[,count=M]   packets sent X ms late\n"
    "                         lose,from=N[,count=M]        the replies to these packets count\n"
    "                                                      as missing (late policy applies)\n"
    "                         disconnect,at=N[,down_s=S]   close the client, accept no one for S "
    "s\n"
    "                         temperature,joint=J,status=S[,from=N]   status 0..3 on joint J\n"
    "                       N counts packets from the first client's accept (0 = the first)\n"
    "  --delay-cycles N     command → motion delay (default 1)\n"
    "  --time-constant S    servo time constant at full stiffness (default 0.025)\n"
    "  --record CSV         write what was received each cycle (positions, stiffness)\n"
    "  --stats JSON         write counters and the final stiffness of every joint at the end\n"
    "  --packets N          stop after N packets\n"
    "  --duration S         stop after S seconds\n"
    "  --once               stop when the first client has left (1 s grace to come back)\n"
    "  --priority P         keep the simulated time at SCHED_FIFO priority P (1..99; 0, the\n"
    "                       default: normal scheduling), as a robot's own side runs (root or\n"
    "                       CAP_SYS_NICE; else a warning)\n"
    "  --lock-memory        lock the simulator's memory (mlockall)\n"
    "\n"
    "Prints 'sketch-lola-sim: ready on PATH' once it listens, and a summary when it stops.\n"
    "Exit codes: 0 stopped, 1 socket or file error, 2 usage error.\n";

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
}

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "sketch-lola-sim: %s (see --help)\n", msg.c_str());
  return 2;
}

bool parse_int(const std::string& s, std::int64_t& out) {
  char* end = nullptr;
  errno = 0;
  const long long v = std::strtoll(s.c_str(), &end, 10);
  if (s.empty() || *end != '\0' || errno != 0) return false;
  out = v;
  return true;
}

bool parse_double(const std::string& s, double& out) {
  char* end = nullptr;
  const double v = std::strtod(s.c_str(), &end);
  if (s.empty() || *end != '\0' || !(v == v) || v > 1e9 || v < -1e9) return false;
  out = v;
  return true;
}

Result<> parse_fault(const std::string& spec, sim::LolaFaults& f) {
  std::vector<std::string> parts;
  std::size_t start = 0;
  for (;;) {
    const std::size_t c = spec.find(',', start);
    parts.push_back(spec.substr(start, c == std::string::npos ? std::string::npos : c - start));
    if (c == std::string::npos) break;
    start = c + 1;
  }
  const std::string kind = parts[0];
  std::int64_t from = -1, count = 0, at = -1, status = -1;
  double ms = 0, down = 0;
  int joint = -1;
  for (std::size_t i = 1; i < parts.size(); ++i) {
    const std::size_t eq = parts[i].find('=');
    if (eq == std::string::npos)
      return fail("--fault " + spec + ": '" + parts[i] + "' is not key=value");
    const std::string k = parts[i].substr(0, eq), v = parts[i].substr(eq + 1);
    bool ok = true;
    if (k == "from") {
      ok = parse_int(v, from) && from >= 0;
    } else if (k == "count") {
      ok = parse_int(v, count) && count >= 0;
    } else if (k == "at") {
      ok = parse_int(v, at) && at >= 0;
    } else if (k == "status") {
      ok = parse_int(v, status) && status >= 0 && status <= 3;
    } else if (k == "ms") {
      ok = parse_double(v, ms) && ms > 0 && ms < 1000;
    } else if (k == "down_s") {
      ok = parse_double(v, down) && down >= 0 && down < 3600;
    } else if (k == "joint") {
      joint = joint_index(v);
      ok = joint >= 0;
    } else {
      return fail("--fault " + spec + ": unknown key '" + k + "'");
    }
    if (!ok) return fail("--fault " + spec + ": bad value for " + k + ": '" + v + "'");
  }
  if (kind == "drop") {
    if (from < 0) return fail("--fault " + spec + ": drop needs from=N");
    f.drop.from = from;
    f.drop.count = count;
  } else if (kind == "late") {
    if (from < 0 || ms <= 0) return fail("--fault " + spec + ": late needs from=N and ms=X");
    f.late.from = from;
    f.late.count = count;
    f.late_ms = ms;
  } else if (kind == "lose") {
    if (from < 0) return fail("--fault " + spec + ": lose needs from=N");
    f.lose.from = from;
    f.lose.count = count;
  } else if (kind == "disconnect") {
    if (at < 0) return fail("--fault " + spec + ": disconnect needs at=N");
    f.disconnect_at = at;
    f.disconnect_down_s = down;
  } else if (kind == "temperature") {
    if (joint < 0 || status < 0) {
      return fail("--fault " + spec + ": temperature needs joint=NAME and status=0..3");
    }
    f.temperature.push_back({joint, static_cast<int>(status), from < 0 ? 0 : from});
  } else {
    return fail("--fault " + spec + ": unknown kind '" + kind +
                "' (drop, late, lose, disconnect, temperature)");
  }
  return ok();
}

struct SimArgs {
  sim::LolaServerOptions o;
  std::string stats_path, config_path;
  std::vector<std::pair<int, double>> initial;
  double duration_s = 0, pen_mass_kg = -1, table_offset_m = 0, hand_noise = 0;
  std::string hand_guide;
  bool no_table = false, lock_memory = false;
  std::int64_t priority = 0;
};

// The command line; -1 to go on, else the exit code.
int parse_sim_args(int argc, char** argv, SimArgs& a) {
  for (int i = 1; i < argc; ++i) {
    const std::string f = argv[i];
    auto value = [&](std::string& out) {
      if (i + 1 >= argc) return false;
      out = argv[++i];
      return true;
    };
    std::string v;
    if (f == "--help" || f == "-h") {
      std::fputs(kUsage.data(), stdout);
      return 0;
    } else if (f == "--once") {
      a.o.exit_when_client_leaves = true;
    } else if (f == "--no-table") {
      a.no_table = true;
    } else if (f == "--lock-memory") {
      a.lock_memory = true;
    } else if (!value(v)) {
      return f.rfind("--", 0) == 0 ? usage_error(f + " needs a value")
                                   : usage_error("unexpected argument '" + f + "'");
    } else if (f == "--socket") {
      a.o.socket_path = v;
    } else if (f == "--hand-guide") {
      a.hand_guide = v;
    } else if (f == "--hand-noise") {
      if (!parse_double(v, a.hand_noise) || a.hand_noise < 0 || a.hand_noise > 0.1) {
        return usage_error("--hand-noise: radians in [0, 0.1]");
      }
    } else if (f == "--table-offset") {
      if (!parse_double(v, a.table_offset_m) || std::abs(a.table_offset_m) > 0.05) {
        return usage_error("--table-offset: metres in [-0.05, 0.05]");
      }
    } else if (f == "--pen-mass") {
      if (!parse_double(v, a.pen_mass_kg) || a.pen_mass_kg < 0 || a.pen_mass_kg > 0.2) {
        return usage_error("--pen-mass: kilograms in [0, 0.2]");
      }
    } else if (f == "--config") {
      a.config_path = v;
    } else if (f == "--initial") {
      const std::size_t eq = v.find('=');
      double rad = 0;
      const int j = eq == std::string::npos ? -1 : joint_index(v.substr(0, eq));
      if (j < 0 || !parse_double(v.substr(eq + 1), rad)) {
        return usage_error("--initial " + v + ": expected NAOJOINT=RAD");
      }
      a.initial.emplace_back(j, rad);
    } else if (f == "--late-policy") {
      if (v == "hold") {
        a.o.late_policy = sim::LatePolicy::hold;
      } else if (v == "limp") {
        a.o.late_policy = sim::LatePolicy::limp;
      } else {
        return usage_error("--late-policy: expected hold or limp, got '" + v + "'");
      }
    } else if (f == "--fault") {
      if (auto r = parse_fault(v, a.o.faults); !r) return usage_error(r.error());
    } else if (f == "--priority") {
      if (!parse_int(v, a.priority) || a.priority < 0 || a.priority > 99) {
        return usage_error("--priority: 0 (normal scheduling) to 99");
      }
    } else if (f == "--delay-cycles") {
      std::int64_t n = 0;
      if (!parse_int(v, n) || n < 0 || n > 7) return usage_error("--delay-cycles: 0 to 7");
      a.o.plant.delay_ticks = static_cast<int>(n);
    } else if (f == "--time-constant") {
      if (!parse_double(v, a.o.plant.time_constant_s) || a.o.plant.time_constant_s <= 0 ||
          a.o.plant.time_constant_s > 10) {
        return usage_error("--time-constant: a number of seconds in (0, 10]");
      }
    } else if (f == "--record") {
      a.o.record_path = v;
    } else if (f == "--stats") {
      a.stats_path = v;
    } else if (f == "--packets") {
      if (!parse_int(v, a.o.max_packets) || a.o.max_packets < 1) {
        return usage_error("--packets: a count >= 1");
      }
    } else if (f == "--duration") {
      if (!parse_double(v, a.duration_s) || a.duration_s <= 0) {
        return usage_error("--duration: a number of seconds > 0");
      }
    } else {
      return usage_error("unknown option '" + f + "'");
    }
  }
  return -1;
}

// The body from the set-up (--config): the table under the pen, the pen's mass, where the
// joints start; then --initial's angles.
int apply_setup(SimArgs& a) {
  if (!a.config_path.empty()) {
    auto setup = tools::load_setup_or_report(a.config_path);
    if (!setup) return 1;
    config::RobotConfig* cfg = &setup->robot;
    const auto start = hal::backends::start_angles(*setup);
    if (auto t = hal::backends::nao_sim_table(setup->robot); t && !a.no_table) {
      a.o.plant.table = *t;
      a.o.plant.table.z_m += a.table_offset_m;
    }
    if (a.pen_mass_kg >= 0) a.o.plant.arm.pen_mass_kg = a.pen_mass_kg;
    for (std::size_t i = 0; i < cfg->joints.size(); ++i) {
      const int k = joint_index(cfg->joints[i].name);
      if (k < 0 || !start[i]) continue;
      a.o.plant.initial_rad[static_cast<std::size_t>(k)] = *start[i];
    }
    // A body with weight starts where it can rest limp: the set-up's rest pose, if it has one.
    const auto& rest = cfg->safety.rest_pose_rad;
    for (std::size_t i = 0; i < rest.size() && i < cfg->joints.size(); ++i) {
      const int k = joint_index(cfg->joints[i].name);
      if (k >= 0) a.o.plant.initial_rad[static_cast<std::size_t>(k)] = rest[i];
    }
  }
  for (const auto& [j, rad] : a.initial) a.o.plant.initial_rad[static_cast<std::size_t>(j)] = rad;
  return 0;
}

// --hand-guide: a person's hand moving the joints, as a script.
int apply_hand_guide(SimArgs& a) {
  if (!a.hand_guide.empty()) {
    auto g = core::load_hand_guide(a.hand_guide);
    if (!g) {
      std::fprintf(stderr, "sketch-lola-sim: %s\n", g.error().c_str());
      return 1;
    }
    for (std::size_t c = 0; c < g->joints.size(); ++c) {
      const int k = joint_index(g->joints[c]);
      if (k < 0) {
        std::fprintf(stderr, "sketch-lola-sim: %s: '%s' is not a NAO joint\n", a.hand_guide.c_str(),
                     g->joints[c].c_str());
        return 1;
      }
      a.o.plant.guide[static_cast<std::size_t>(k)] = g->tracks[c];
    }
    a.o.plant.guide_noise_rad = a.hand_noise;
  }
  return 0;
}

// LoLA's server until the client leaves (--once), the duration or a signal; then its stats.
int serve(SimArgs& a) {
  // Before any other thread: the timer thread below inherits it, harmlessly (it sleeps).
  tools::apply_simulator_realtime("sketch-lola-sim", static_cast<int>(a.priority), a.lock_memory);
  sim::LolaServer server(a.o);
  if (auto r = server.open(); !r) {
    std::fprintf(stderr, "%s\n", r.error().c_str());
    return 1;
  }
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  std::fprintf(stderr, "sketch-lola-sim: ready on %s\n", a.o.socket_path.c_str());
  std::thread timer;
  if (a.duration_s > 0) {
    timer = std::thread([duration_s = a.duration_s] {
      const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(duration_s);
      while (!g_stop.load() && std::chrono::steady_clock::now() < end) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
      }
      g_stop.store(true);
    });
  }
  server.run(g_stop);
  g_stop.store(true);
  if (timer.joinable()) timer.join();
  const sim::LolaServerStats& s = server.stats();
  std::fprintf(stderr,
               "sketch-lola-sim: %llu packets, %llu replies, %llu cycles without a reply, %llu "
               "maps, %llu clients, %llu garbage%s%s\n",
               static_cast<unsigned long long>(s.packets),
               static_cast<unsigned long long>(s.replies), static_cast<unsigned long long>(s.late),
               static_cast<unsigned long long>(s.maps), static_cast<unsigned long long>(s.clients),
               static_cast<unsigned long long>(s.garbage), s.garbage_message.empty() ? "" : ": ",
               s.garbage_message.c_str());
  if (!a.stats_path.empty()) {
    if (auto r = tools::write_file_atomically(a.stats_path, server.stats_json() + "\n"); !r) {
      std::fprintf(stderr, "sketch-lola-sim: %s\n", r.error().c_str());
      return 1;
    }
  }
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  SimArgs a;
  if (int rc = parse_sim_args(argc, argv, a); rc >= 0) return rc;
  if (int rc = apply_setup(a)) return rc;
  if (int rc = apply_hand_guide(a)) return rc;
  return serve(a);
}
