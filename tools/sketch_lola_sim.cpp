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
#include "common/flags.hpp"
#include "sketchbot/core/hand_guide.hpp"
#include "sketchbot/hal/nao/joints.hpp"
#include "sketchbot/hal/nao/sim/lola_server.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::hal::nao;

constexpr const char* kHead =
    "usage: sketch-lola-sim [--socket PATH] [--config FILE] [--no-table] [--pen-mass KG]\n"
    "                       [--table-offset M] [--hand-guide SCRIPT.csv [--hand-noise RAD]]\n"
    "                       [--initial JOINT=RAD]...\n"
    "                       [--late-policy hold|limp] [--fault SPEC]... [--press B@S[:HOLD]]...\n"
    "                       [--delay-cycles N]\n"
    "                       [--time-constant S] [--record CSV] [--stats JSON]\n"
    "                       [--packets N] [--duration S] [--once]\n"
    "                       [--priority P] [--lock-memory]\n"
    "\n"
    "Serves a LoLA socket for a simulated NAO V6: an exact 896-byte msgpack sensor map every\n"
    "12 ms on an absolute timer, and the client's replies read as a msgpack stream (split and\n"
    "concatenated maps are legal; the last value of a key wins) driving 25 simulated joint\n"
    "servos (lag, speed limits, stiffness). sketchd with backend nao/lola draws against it.\n"
    "\n";

constexpr const char* kTail =
    "\n"
    "--fault SPEC is KIND[,key=value]...:\n"
    "  drop,from=N[,count=M]        packets not sent (count 0 = all)\n"
    "  late,from=N,ms=X[,count=M]   packets sent X ms late\n"
    "  lose,from=N[,count=M]        the replies to these packets count as missing (late policy\n"
    "                               applies)\n"
    "  disconnect,at=N[,down_s=S]   close the client, accept no one for S s\n"
    "  temperature,joint=J,status=S[,from=N]   status 0..3 on joint J\n"
    "N counts packets from the first client's accept (0 = the first).\n"
    "\n"
    "Prints 'sketch-lola-sim: ready on PATH' once it listens, and a summary when it stops.\n"
    "Exit codes: 0 stopped, 1 socket or file error, 2 usage error.\n";

std::atomic<bool> g_stop{false};
void on_signal(int) {
  g_stop.store(true);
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

// An integer of the simulator's options in [lo, hi].
tools::FlagSetter int64_in(std::int64_t& target, std::int64_t lo, std::int64_t hi,
                           std::string what) {
  return [&target, lo, hi, what = std::move(what)](std::string_view v) -> Result<> {
    long long n = 0;
    if (!tools::parse_integer(v, n) || n < lo || n > hi) return fail(what);
    target = n;
    return ok();
  };
}

// The command line, declared once; -1 to go on, else the exit code.
int parse_sim_args(int argc, char** argv, SimArgs& a) {
  bool help = false;
  tools::Flags flags(kHead, kTail);
  flags
      .add("--socket", "PATH", "the socket to serve (default /tmp/robocup)",
           tools::text(a.o.socket_path, "a socket path"))
      .add("--config", "FILE",
           "start the set-up's joints at its safety.rest_pose (else hold_rad), put the set-up's "
           "table under the pen (its paper plane, from the calibration; the pen tip cannot pass "
           "it)",
           tools::text(a.config_path))
      .on("--no-table", "no table, even with --config", a.no_table)
      .add("--hand-guide", "F",
           "a hand moves the joints along the script F (t_s,<joint>,... in radians; "
           "docs/robot-setup.md), whatever the servos do: teach-in calibration (sketch-calibrate "
           "teach) without a person",
           tools::text(a.hand_guide))
      .add("--hand-noise", "RAD", "white noise on the guided joints (default 0)",
           tools::number(a.hand_noise, 0, 0.1, "radians in [0, 0.1]"))
      .add("--table-offset", "M",
           "the table this much higher (metres; negative: lower) than the set-up's "
           "table.drawing_height_m says: what sketchd --touch-off finds",
           tools::number(a.table_offset_m, -0.05, 0.05, "metres in [-0.05, 0.05]"))
      .add("--pen-mass", "KG", "the pen at the tool point (default 0.010)",
           tools::number(a.pen_mass_kg, 0, 0.2, "kilograms in [0, 0.2]"))
      .add("--initial", "J=RAD", "start joint J (a NAO name) at RAD",
           [&a](std::string_view v) -> Result<> {
             const std::size_t eq = v.find('=');
             double rad = 0;
             const int j =
                 eq == std::string_view::npos ? -1 : joint_index(std::string(v.substr(0, eq)));
             if (j < 0 || !tools::parse_number(v.substr(eq + 1), rad)) return fail("NAOJOINT=RAD");
             a.initial.emplace_back(j, rad);
             return ok();
           })
      .add("--late-policy", "P", "a cycle without a reply: hold the last command (default) or limp",
           tools::choice(a.o.late_policy,
                         {{"hold", sim::LatePolicy::hold}, {"limp", sim::LatePolicy::limp}},
                         "hold or limp"))
      .add("--fault", "SPEC", "a fault to inject (repeatable; the kinds are below)",
           [&a](std::string_view v) -> Result<> {
             if (auto r = parse_fault(std::string(v), a.o.faults); !r) {
               return fail(r.error());  // starts with --fault: said as it is
             }
             return ok();
           })
      .add("--press", "BUTTON@S[:HOLD]",
           "press a button (chest, head-front, head-middle, head-rear) S seconds after the first "
           "client's first packet, for HOLD seconds (default 0.2; repeatable)",
           [&a](std::string_view v) -> Result<> {
             auto p = parse_press(v);
             if (!p) return fail(p.error());
             a.o.presses.push_back(*p);
             return ok();
           })
      .add("--delay-cycles", "N", "command → motion delay (default 1)",
           tools::integer(a.o.plant.delay_ticks, 0, 7))
      .add("--time-constant", "S", "servo time constant at full stiffness (default 0.025)",
           tools::number(a.o.plant.time_constant_s, 1e-9, 10, "a number of seconds in (0, 10]"))
      .add("--record", "CSV", "write what was received each cycle (positions, stiffness)",
           tools::text(a.o.record_path))
      .add("--stats", "JSON", "write counters and the final stiffness of every joint at the end",
           tools::text(a.stats_path))
      .add("--packets", "N", "stop after N packets",
           int64_in(a.o.max_packets, 1, INT64_MAX, "a count >= 1"))
      .add("--duration", "S", "stop after S seconds",
           tools::number(a.duration_s, 1e-9, 1e9, "a number of seconds > 0"))
      .on("--once", "stop when the first client has left (1 s grace to come back)",
          a.o.exit_when_client_leaves)
      .add("--priority", "P",
           "keep the simulated time at SCHED_FIFO priority P (1..99; 0, the default: normal "
           "scheduling), as a robot's own side runs (root or CAP_SYS_NICE; else a warning)",
           int64_in(a.priority, 0, 99, "an integer in [0, 99]"))
      .on("--lock-memory", "lock the simulator's memory (mlockall)", a.lock_memory)
      .on("-h, --help", "this text", help);
  return tools::read_command_line(flags, {argv + 1, argv + argc}, help, tools::no_words,
                                  "sketch-lola-sim");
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
