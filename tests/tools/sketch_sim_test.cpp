// sketch-sim's command line, run as a process (its CAN behaviour is in tests/hil/).
#include <CppUTest/TestHarness.h>

#include <fstream>

#include "support/process.hpp"

using namespace sketchbot::test;

namespace {
bool contains(const std::string& text, const std::string& part) {
  return text.find(part) != std::string::npos;
}
}  // namespace

TEST_GROUP(SketchSim){};

TEST(SketchSim, HelpDescribesTheFaultsAndExitsZero) {
  const auto r = run_process(bin("sketch-sim"), {"--help"});
  LONGS_EQUAL(0, r.exit_code);
  CHECK(contains(r.out, "--fault SPEC"));
  CHECK(contains(r.out, "bus-off"));
}

TEST(SketchSim, UsageErrorsExitTwo) {
  auto r = run_process(bin("sketch-sim"), {"--config", source("config/vcan-hil.yaml")});
  LONGS_EQUAL(2, r.exit_code);
  CHECK(contains(r.err, "--iface is required"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config"});
  LONGS_EQUAL(2, r.exit_code);
  CHECK(contains(r.err, "--config needs a value"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--bogus"});
  LONGS_EQUAL(2, r.exit_code);
  CHECK(contains(r.err, "unknown option --bogus (see --help)"));
}

TEST(SketchSim, APriorityOutsideZeroTo99IsAUsageError) {
  // The simulators' real-time options (docs/reliability.md, "Tests under load"): sketch-sim's
  // and sketch-lola-sim's --priority take 0 (normal scheduling) to 99.
  for (const char* bad : {"100", "-1", "high"}) {
    auto r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--priority", bad});
    LONGS_EQUAL(2, r.exit_code);
    const std::string want = std::string("--priority: '") + bad + "' is not an integer in [0, 99]";
    CHECK_TEXT(contains(r.err, want), r.err.c_str());
    r = run_process(bin("sketch-lola-sim"), {"--priority", bad});
    LONGS_EQUAL(2, r.exit_code);
    CHECK_TEXT(contains(r.err, want), r.err.c_str());
  }
}

TEST(SketchSim, BadFaultSpecsAreNamed) {
  const std::string cfg = source("config/vcan-hil.yaml");
  auto r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--fault", "melt"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "--fault 'melt': unknown kind 'melt'"));
  r = run_process(bin("sketch-sim"),
                  {"--iface", "vcan0", "--config", cfg, "--fault", "silent,joint=Nope"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "no joint named 'Nope'"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--fault", "late"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "late needs joint=NAME"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--fault",
                                      "stuck,joint=RElbowRoll,after=x"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "after= needs a whole number of frames"));
}

TEST(SketchSim, TheProtocolMustBeTheSetUpsAndCia402FaultsAreNamed) {
  const std::string cfg = source("config/cia402-arm.yaml");
  auto r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--protocol", "x"});
  LONGS_EQUAL(2, r.exit_code);
  CHECK(contains(r.err, "--protocol: 'x' is not mit or cia402"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--protocol", "mit"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "backend.protocol is cia402; --protocol mit would play drives nobody"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--fault", "stuck"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "unknown kind 'stuck' for CiA 402 drives (emcy, blocked, silent"));
  r = run_process(bin("sketch-sim"),
                  {"--iface", "vcan0", "--config", cfg, "--fault", "emcy,joint=elbow,code=zz"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "code= needs a 16-bit hexadecimal EMCY code"));
  r = run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", cfg, "--fault", "silent"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "silent needs joint=NAME"));
}

TEST(SketchSim, AConfigWithoutSimBlocksIsRefusedAtTheJoint) {
  const std::string dir = temp_dir("sketch-sim");
  std::string text = read_file(source("config/can-arm.yaml"));
  // Drop the first joint's sim block.
  const auto at = text.find("    sim: {inertia_kg_m2: 0.06");
  text.erase(at, text.find('\n', at) - at + 1);
  std::ofstream(dir + "/arm.yaml") << text;
  const auto r =
      run_process(bin("sketch-sim"), {"--iface", "vcan0", "--config", dir + "/arm.yaml"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK_TEXT(
      contains(r.err, dir + "/arm.yaml:28:5: joints[0] (base_yaw): sketch-sim needs its sim"),
      r.err.c_str());
}

TEST(SketchSim, AnInterfaceItCannotOpenIsExplained) {
  // On a kernel without CAN the reason is that; with CAN, that the interface does not exist.
  const auto r = run_process(
      bin("sketch-sim"),
      {"--iface", "sbnone0", "--config", source("config/vcan-hil.yaml"), "--duration", "1"});
  LONGS_EQUAL(1, r.exit_code);
  CHECK(contains(r.err, "CAN interface 'sbnone0': "));
  CHECK(contains(r.err, "this kernel has no SocketCAN") ||
        contains(r.err, "ip link add dev sbnone0 type vcan"));
}
