// sketch-kin: forward and inverse kinematics of the NAO right arm on CSV rows.
#include <cstdio>
#include <iostream>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/kinematics/ik.hpp"
#include "sketchbot/motion/geometry.hpp"

namespace {

using namespace sketchbot;
using namespace sketchbot::kinematics;

constexpr const char* kHead =
    "usage: sketch-kin fk|ik [--config FILE]\n"
    "\n"
    "Kinematics of the NAO right arm, one CSV row per line on stdin, one result per line on\n"
    "stdout. Units: radians and metres, NAO torso frame (x forward, y left, z up).\n"
    "\n"
    "  fk   rows RShoulderPitch,RShoulderRoll,RElbowYaw,RElbowRoll,RWristYaw -> x,y,z\n"
    "       (the 5-DOF chain); rows of 3 (RShoulderPitch,RShoulderRoll,RElbowRoll) use the\n"
    "       config's model with RElbowYaw and RWristYaw at their held angles\n"
    "  ik   rows x,y,z -> RShoulderPitch,RShoulderRoll,RElbowRoll, or the status name\n"
    "       (out_of_reach, outside_limits, singular, non_finite_input for nan/inf); each\n"
    "       solution seeds the next row\n"
    "\n";

constexpr const char* kTail =
    "\n"
    "A header line is skipped. A malformed row is reported as 'line N: reason' on stderr and\n"
    "prints nothing; the exit code is then 1 after all rows are processed (2: usage error).\n";

int usage_error(const std::string& msg) {
  std::fprintf(stderr, "sketch-kin: %s\n", msg.c_str());
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::string mode, config_path;
  bool help = false;
  tools::Flags flags(kHead, kTail);
  flags
      .add("--config", "FILE",
           "robot set-up (geometry, limits, pen offset, held joints); default: the official NAO "
           "H25 geometry with the pen on the forearm axis",
           tools::text(config_path))
      .on("-h, --help", "this text", help);
  const auto mode_word = [&mode](std::string_view a) -> Result<> {
    if (!mode.empty() || (a != "fk" && a != "ik")) return tools::no_words(a);
    mode = std::string(a);
    return ok();
  };
  if (const int rc =
          tools::read_command_line(flags, {argv + 1, argv + argc}, help, mode_word, "sketch-kin");
      rc >= 0)
    return rc;
  if (mode.empty()) return usage_error("say fk or ik (see --help)");

  ArmModel model = ArmModel::nao_default();
  if (!config_path.empty()) {
    auto setup = tools::load_setup_or_report(config_path);
    if (!setup) return 1;
    config::RobotConfig* cfg = &setup->robot;
    auto m = motion::arm_model(*cfg);
    if (!m) {
      std::fprintf(stderr, "%s: %s\n", config_path.c_str(), m.error().c_str());
      return 1;
    }
    model = *m;
  }
  // The 5-value FK uses the full chain with the config's geometry and pen.
  ArmModel full = model;
  full.kind = kinematics::ArmKind::full_5dof;

  bool failed = false;
  std::string line;
  DrivenJoints seed = DrivenJoints::Zero();
  for (long n = 1; std::getline(std::cin, line); ++n) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.find_first_not_of(" \t") == std::string::npos) continue;
    if (n == 1 && tools::looks_like_header(line)) continue;
    const auto row = tools::parse_number_row(line, mode == "ik");
    if (!row) {
      std::fprintf(stderr, "line %ld: %s\n", n, row.error().c_str());
      failed = true;
      continue;
    }
    const auto& v = *row;
    if (mode == "fk") {
      Vec3 p;
      if (v.size() == 5) {
        p = fk_full(full, NaoJoints(v[0], v[1], v[2], v[3], v[4]));
      } else if (v.size() == 3) {
        p = fk(model, DrivenJoints(v[0], v[1], v[2]));
      } else {
        std::fprintf(stderr, "line %ld: expected 5 joint angles (or 3), got %zu values\n", n,
                     v.size());
        failed = true;
        continue;
      }
      std::printf("%.9f,%.9f,%.9f\n", p.x(), p.y(), p.z());
    } else {
      if (v.size() != 3) {
        std::fprintf(stderr, "line %ld: expected x,y,z, got %zu values\n", n, v.size());
        failed = true;
        continue;
      }
      DrivenJoints q;
      const IkStatus s = ik(model, Vec3(v[0], v[1], v[2]), seed, q);
      if (s == IkStatus::ok) {
        std::printf("%.9f,%.9f,%.9f\n", q[0], q[1], q[2]);
        seed = q;
      } else {
        std::printf("%.*s\n", static_cast<int>(to_string(s).size()), to_string(s).data());
      }
    }
  }
  return failed ? 1 : 0;
}
