// sketch-calibrate teach: the table→robot calibration taught by hand. The arm is held soft
// through its backend (its own lifecycle: configure, activate, the cycle, deactivate, close);
// a person puts the pen tip on each marked table point in turn; the forward kinematics of the
// measured joints is recorded when they press Enter (or, with --auto, once the tip has been
// still); at the end the pairs are fitted with the existing methods and checked point by point.
#include "sketch_calibrate_teach.hpp"

#include <poll.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <optional>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "common/bring_up.hpp"
#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "common/yaml_edit.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/calibration.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/motion/geometry.hpp"

namespace sketchbot::tools {

using teach::load_points;
using teach::parse_xy;
using teach::TeachOptions;

namespace {

constexpr const char* kTeachHead =
    "usage: sketch-calibrate teach --config FILE [--points P.csv | --at X,Y ...] [--auto]\n"
    "                              [--method lsq|rigid] [--stiffness S] [--still-s S]\n"
    "                              [--timeout S] [--pairs OUT.csv] [--write] [--clock "
    "real|virtual]\n"
    "\n"
    "Teach-in calibration: connects to the arm through the set-up's backend and holds it soft;\n"
    "for each table point in turn, put the pen tip on it and press Enter (or hold it still with\n"
    "--auto). The pen tip's position from the measured joints is recorded; the pairs are fitted\n"
    "(default lsq) and every point's residual (predicted by a fit of the others) is printed,\n"
    "with the points that disagree. The calibration block is printed, or with --write put into\n"
    "FILE (its other lines and comments kept).\n"
    "\n";

constexpr const char* kTeachTail =
    "\n"
    "Exit codes: 0 calibrated, 1 a bad set-up or points, a backend failure or a failed fit\n"
    "(nothing written), 2 usage error, 3 stopped by SIGINT, SIGTERM, SIGHUP or SIGQUIT\n"
    "(Ctrl-Z, SIGTTIN, SIGTTOU and SIGPIPE are ignored).\n";

std::atomic<bool> g_stop{false};
std::atomic<int> g_enters{0};
extern "C" void on_teach_signal(int) {
  g_stop.store(true);
}

int usage(const std::string& msg) {
  std::fprintf(stderr, "sketch-calibrate teach: %s\n", msg.c_str());
  return 2;
}

}  // namespace

namespace {

// The command line, declared once; -1 to go on, else the exit code.
int parse_teach(std::span<const std::string_view> args, TeachOptions& o) {
  bool help = false;
  Flags flags(kTeachHead, kTeachTail);
  flags.add("--config", "FILE", "the robot set-up (its backend holds the arm)", text(o.config_path))
      .add("--points", "P.csv",
           "table points x,y (metres, table frame), one per line; default: the drawing "
           "region's four corners 10 mm in, and its centre",
           text(o.points_path))
      .add("--at", "X,Y", "a table point (repeatable; instead of --points)",
           [&o](std::string_view v) -> Result<> {
             std::array<double, 2> p{};
             if (!parse_xy(std::string(v), p)) return fail("X,Y in metres, e.g. --at 0.02,0.01");
             o.points.push_back(p);
             return ok();
           })
      .on("--auto",
          "record a point once the tip has been still for --still-s (default 1.0 s, 0.3 mm "
          "RMS) at least 5 mm from the last one recorded (or the start)",
          o.automatic)
      .add("--method", "M", "the fit: lsq (default) or rigid",
           choice(o.method_name, {{"lsq", std::string("lsq")}, {"rigid", std::string("rigid")}},
                  "lsq or rigid"))
      .add("--stiffness", "S",
           "position backends (NAO): the servos' stiffness while teaching (default 0.3; the "
           "gravity feedforward, when configured, holds the arm's weight); effort backends "
           "(CAN): limp (kp 0) with the joints' impedance kd as damping",
           number(o.stiffness, 0.0, 1.0, "a number in [0, 1]"))
      .add("--still-s", "S", "how long the tip is still before --auto records it (seconds)",
           number(o.still_s, 0.2, 30.0, "seconds in [0.2, 30]"))
      .add("--timeout", "S", "give up on a point after S seconds (default 300)",
           number(o.timeout_s, 1.0, 3600.0, "seconds in [1, 3600]"))
      .add("--pairs", "OUT.csv", "also write the pairs (sketch-calibrate PAIRS.csv reads them)",
           text(o.pairs_path))
      .on("--write", "put the calibration block into FILE", o.write)
      .add("--clock", "C", "real (default) or virtual (lock-step with a simulated backend)",
           choice(o.real, {{"real", true}, {"virtual", false}}, "real or virtual"))
      .on("-h, --help", "this text", help);
  if (const int rc = read_command_line(flags, {args.begin(), args.end()}, help, no_words,
                                       "sketch-calibrate teach");
      rc >= 0)
    return rc;
  if (o.config_path.empty()) return usage("--config FILE is required (see --help)");
  if (!o.points_path.empty() && !o.points.empty())
    return usage("give --points or --at, not both (see --help)");
  return -1;
}

// The pen tip over the last still_s, and when a point is taken: Enter, or (--auto) the tip
// still within 0.3 mm of its mean for still_s, away from the last point taken.
class PointTaker {
 public:
  PointTaker(const TeachOptions& o, double period) : o_(o), period_(period) {}
  // This cycle's tip (if the joints were finite); true when a point is taken now, in `mean`.
  bool step(double t, const std::optional<Eigen::Vector3d>& tip, bool first, int enters,
            Eigen::Vector3d& mean) {
    if (tip) {
      // Where the arm starts counts as taken: the first point is where it is moved to.
      if (recent_.empty() && first && last_.x() > 1e8) last_ = *tip;
      recent_.push_back({t, *tip});
      while (!recent_.empty() && recent_.front().t < t - o_.still_s) recent_.pop_front();
    }
    bool take = false;
    if (o_.automatic) {
      if (!recent_.empty() && t - recent_.front().t >= o_.still_s - 1.5 * period_) {
        Eigen::Vector3d m = Eigen::Vector3d::Zero();
        for (const Sample& r : recent_) m += r.p;
        m /= static_cast<double>(recent_.size());
        double sq = 0;
        for (const Sample& r : recent_) sq += (r.p - m).squaredNorm();
        const double spread = std::sqrt(sq / static_cast<double>(recent_.size()));
        take = spread < 0.0003 && (m - last_).norm() > 0.005;
      }
    } else {
      take = enters != enters_seen_ && !recent_.empty();
      enters_seen_ = enters;
    }
    if (!take) return false;
    // The mean over the last 0.25 s (or what there is).
    mean = Eigen::Vector3d::Zero();
    int n = 0;
    for (const Sample& r : recent_) {
      if (r.t >= t - 0.25) {
        mean += r.p;
        ++n;
      }
    }
    mean /= n;
    last_ = mean;
    return true;
  }
  void seen(int enters) { enters_seen_ = enters; }

 private:
  struct Sample {
    double t;
    Eigen::Vector3d p;
  };
  const TeachOptions& o_;
  double period_;
  std::deque<Sample> recent_;  // allocates: a tool, not the loop
  Eigen::Vector3d last_{1e9, 1e9, 1e9};
  int enters_seen_ = 0;
};

// Holds the arm soft and records the pairs; "" when every point was taken, else why not.
std::string record_pairs(const TeachOptions& o, const config::RobotConfig& cfg,
                         const kinematics::ArmModel& arm, BringUp& up,
                         std::vector<kinematics::CalibrationPair>& pairs) {
  hal::Backend& backend = up.backend();
  const bool effort = backend.command_interface() == hal::CommandInterface::effort;
  const kinematics::JointLayout layout = cfg.layout();
  const double period = cfg.loop.period_s;
  const auto period_ns = static_cast<std::int64_t>(period * 1e9 + 0.5);
  std::int64_t next = up.clock().now_ns();
  PointTaker taker(o, period);
  taker.seen(g_enters.load());
  double t = 0, point_t0 = 0;
  hal::JointState s;
  hal::JointCommand cmd;
  auto prompt = [&](std::size_t k) {
    std::printf("point %zu/%zu: put the pen tip on table (%.1f, %.1f) mm%s\n", k + 1,
                o.points.size(), o.points[k][0] * 1e3, o.points[k][1] * 1e3,
                o.automatic ? " and hold it still" : " and press Enter");
    std::fflush(stdout);
  };
  prompt(0);
  while (pairs.size() < o.points.size()) {
    if (backend.read(s) == hal::Status::fault)
      return "the backend faulted: " + backend.report().fault;
    if (g_stop.load()) return "stopped by a signal";
    // Hold soft where the arm is: the command follows the measurement.
    cmd = hal::JointCommand{};
    for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
      cmd.position_rad[i] = s.position_rad[i];
      if (effort) {
        cmd.kd[i] = cfg.joints[i].impedance_kd;
      } else {
        cmd.stiffness[i] = o.stiffness;
      }
    }
    (void)backend.write(cmd);
    kinematics::DrivenJoints d;
    bool finite = true;
    for (int k = 0; k < 3; ++k) {
      d[k] = s.position_rad[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
      finite = finite && std::isfinite(d[k]);
    }
    Eigen::Vector3d mean;
    const auto tip = finite ? std::optional<Eigen::Vector3d>(kinematics::fk(arm, d)) : std::nullopt;
    if (taker.step(t, tip, pairs.empty(), g_enters.load(), mean)) {
      const std::size_t k = pairs.size();
      pairs.push_back(
          {Eigen::Vector3d(o.points[k][0], o.points[k][1], cfg.table.drawing_height_m), mean});
      std::printf("point %zu/%zu: recorded the pen tip at robot (%.2f, %.2f, %.2f) mm\n", k + 1,
                  o.points.size(), mean.x() * 1e3, mean.y() * 1e3, mean.z() * 1e3);
      point_t0 = t;
      if (pairs.size() < o.points.size()) prompt(pairs.size());
    }
    if (t - point_t0 > o.timeout_s)
      return "no point recorded within " + fmt("%.0f", o.timeout_s) + " s (point " +
             std::to_string(pairs.size() + 1) + ")";
    t += period;
    next += period_ns;
    if (backend.pacing() != hal::Pacing::hardware) up.clock().sleep_until_ns(next);
  }
  return "";
}

// The session around the recording: configure, activate, Enter's reader, deactivate, close.
int teach_session(const TeachOptions& o, const config::RobotConfig& cfg,
                  const kinematics::ArmModel& arm, BringUp& up,
                  std::vector<kinematics::CalibrationPair>& pairs) {
  hal::Backend& backend = up.backend();
  const bool effort = backend.command_interface() == hal::CommandInterface::effort;
  std::printf("sketch-calibrate teach: %s; %zu points; %s\n", std::string(backend.name()).c_str(),
              o.points.size(),
              effort ? "the joints limp (kp 0), damped by their impedance kd: guide the arm by hand"
                     : ("the servos held soft at stiffness " + fmt("%.2f", o.stiffness) +
                        ", following where the arm is put")
                           .c_str());
  if (up.power_up("sketch-calibrate teach")) return 1;
  // Enter on the terminal (or a line on stdin) records a point: a reader thread counts them.
  std::atomic<bool> reading{!o.automatic};
  std::thread enter_reader;
  if (!o.automatic) {
    enter_reader = std::thread([&reading] {
      while (reading.load()) {
        pollfd p{0, POLLIN, 0};
        if (poll(&p, 1, 100) <= 0) continue;
        char c = 0;
        const ssize_t n = ::read(0, &c, 1);
        if (n <= 0) break;  // stdin closed
        if (c == '\n') g_enters.fetch_add(1);
      }
    });
  }
  const std::string failure = record_pairs(o, cfg, arm, up, pairs);
  reading.store(false);
  if (enter_reader.joinable()) enter_reader.join();
  up.power_down("sketch-calibrate teach");
  if (!failure.empty()) {
    std::fprintf(stderr, "sketch-calibrate teach: %s; nothing written\n", failure.c_str());
    return g_stop.load() ? 3 : 1;
  }
  return 0;
}

}  // namespace

int run_teach(std::span<const std::string_view> args) {
  TeachOptions o;
  if (int rc = parse_teach(args, o); rc >= 0) return rc;
  auto setup = load_setup_or_report(o.config_path);
  if (!setup) return 1;
  const config::RobotConfig& cfg = setup->robot;
  if (int rc = load_points(o, cfg)) return rc;
  auto arm = motion::arm_model(cfg);
  if (!arm) {
    std::fprintf(stderr, "%s: %s\n", o.config_path.c_str(), arm.error().c_str());
    return 1;
  }
  BringUp up(o.real);
  if (int rc = up.make_backend(*setup, "sketch-calibrate teach")) return rc;
  BringUp::install_signals(on_teach_signal);  // Ctrl-Z is ignored: the arm is held soft meanwhile
  std::vector<kinematics::CalibrationPair> pairs;
  if (int rc = teach_session(o, cfg, *arm, up, pairs)) return rc;
  // The fit, and each point against a fit of the others.
  const kinematics::CalibrationMethod method = o.method_name == "rigid"
                                                   ? kinematics::CalibrationMethod::rigid
                                                   : kinematics::CalibrationMethod::lsq;
  const kinematics::CalibrationResult r = kinematics::fit(method, pairs);
  if (r.status != kinematics::CalibrationStatus::ok) {
    std::fprintf(stderr, "sketch-calibrate teach: %s fit failed: %s; nothing written\n",
                 o.method_name.c_str(), r.message.c_str());
    return 1;
  }
  double largest = 0;
  const int disagree = check_points(o, pairs, r, largest);
  return write_calibration(o, pairs, r, largest, disagree);
}

}  // namespace sketchbot::tools
