// The robot config loader: every shipped config loads; every kind of error names its place.
#include <CppUTest/TestHarness.h>

#include <cmath>

#include <filesystem>
#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/nao_geometry.hpp"
#include "support/process.hpp"
#include "support/setup_text.hpp"

using namespace sketchbot::config;
using sketchbot::test::read_file;
using sketchbot::test::source;

namespace {

namespace hal = sketchbot::hal;
namespace kin = sketchbot::kinematics;
using namespace sketchbot::test;

}  // namespace

TEST_GROUP(ShippedConfigs){};

TEST(ShippedConfigs, EveryYamlInConfigLoads) {
  int count = 0;
  for (const auto& entry : std::filesystem::directory_iterator(source("config"))) {
    if (entry.path().extension() != ".yaml") continue;
    Diagnostics d(entry.path().string());
    auto cfg = load_robot_config(entry.path().string(), d);
    if (!cfg) FAIL(d.format_all().c_str());
    ++count;
  }
  CHECK(count >= 1);
}

TEST(ShippedConfigs, LoopbackHasTheOfficialNaoGeometryAndLimits) {
  Diagnostics d("loopback.yaml");
  auto cfg = load_robot_config(source("config/loopback.yaml"), d);
  CHECK_TRUE(cfg.has_value());
  namespace nao = sketchbot::kinematics::nao;
  const auto& g = cfg->arm.geometry;
  DOUBLES_EQUAL(nao::kShoulderOffsetY_m, g.shoulder_offset_y_m, 0);
  DOUBLES_EQUAL(nao::kShoulderOffsetZ_m, g.shoulder_offset_z_m, 0);
  DOUBLES_EQUAL(nao::kUpperArmLength_m, g.upper_arm_length_m, 0);
  DOUBLES_EQUAL(nao::kElbowOffsetY_m, g.elbow_offset_y_m, 0);
  DOUBLES_EQUAL(nao::kLowerArmLength_m, g.lower_arm_length_m, 0);
  DOUBLES_EQUAL(nao::kHandOffsetX_m, g.hand_offset_x_m, 0);
  LONGS_EQUAL(5, cfg->joints.size());
  for (std::size_t i = 0; i < 5; ++i) {
    STRCMP_EQUAL(std::string(nao::kRightArmJoints[i].name).c_str(), cfg->joints[i].name.c_str());
    DOUBLES_EQUAL(nao::kRightArmJoints[i].min_rad, cfg->joints[i].min_rad, 0);
    DOUBLES_EQUAL(nao::kRightArmJoints[i].max_rad, cfg->joints[i].max_rad, 0);
    DOUBLES_EQUAL(nao::kRightArmJoints[i].max_speed_rad_s, cfg->joints[i].max_speed_rad_s, 0);
  }
  CHECK(cfg->arm.model == kin::ArmKind::reduced);
  CHECK(hal::backends::backend_type(cfg->settings) == "loopback");
  CHECK(cfg->loop.clock == ClockMode::virtual_clock);
  DOUBLES_EQUAL(0.01, cfg->loop.period_s, 0);
  LONGS_EQUAL(3, cfg->driven_joint_count());
}

TEST(ShippedConfigs, ValuesAreReadIntoTheStructs) {
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(base_text(), d);
  CHECK_TRUE(cfg.has_value());
  const JointConfig* j = cfg->joint("RElbowRoll");
  CHECK(j != nullptr);
  DOUBLES_EQUAL(0.25, j->pid.kp, 0);
  DOUBLES_EQUAL(5.0, j->pid.ki, 0);
  DOUBLES_EQUAL(40, j->pid.derivative_cutoff_hz, 0);
  DOUBLES_EQUAL(2.0, j->impedance_kp, 0);
  DOUBLES_EQUAL(0.07, j->impedance_kd, 0);
  const hal::mit::MitJointSpec& m =
      std::get<hal::loopback::LoopbackOptions>(cfg->settings).mit.joints[3];
  LONGS_EQUAL(4, m.can_id);
  LONGS_EQUAL(0, m.reply_id);
  CHECK_FALSE(j->hold_rad.has_value());
  CHECK(cfg->joint("RWristYaw")->hold_rad.has_value());
  DOUBLES_EQUAL(0.12, cfg->table.x_max_m, 0);
  DOUBLES_EQUAL(0.01, cfg->table.pen_up_lift_m, 0);
  CHECK(cfg->calibration.table_to_robot.has_value());
  DOUBLES_EQUAL(-0.040, (*cfg->calibration.table_to_robot)[1][3], 0);
  DOUBLES_EQUAL(-1.0, (*cfg->calibration.table_to_robot)[1][0], 0);
  LONGS_EQUAL(5, cfg->loop.overrun.fault_after);
}

TEST_GROUP(ConfigErrors){};

// --- the kinds of error the issue names ---

TEST(ConfigErrors, MalformedYamlNamesTheParserProblem) {
  // An unclosed flow list: libyaml gives up at the next key, where a ',' or ']' was due.
  const std::string text = "version: 1\nloop:\n  period_s: [0.01\n  priority: 3\n";
  expect_error(text, Mark{4, 11},
               "malformed YAML: did not find expected ',' or ']' (while parsing a flow sequence "
               "at line 3)");
}

TEST(ConfigErrors, TabIndentationIsMalformed) {
  const std::string text = "version: 1\narm:\n\tmodel: x\n";
  expect_error(text, Mark{3, 1}, "malformed YAML: found character that cannot start any token");
}

TEST(ConfigErrors, WrongTypeNamesPathAndValue) {
  const std::string text = replaced(base_text(), "period_s: 0.01", "period_s: fast");
  expect_error(text, mark_of(text, "fast"), "loop.period_s: expected a number, got 'fast'");
}

TEST(ConfigErrors, QuotedNumberIsTextNotANumber) {
  const std::string text = replaced(base_text(), "pen_up_lift_m: 0.01", "pen_up_lift_m: \"0.01\"");
  expect_error(text, mark_of(text, "\"0.01\""),
               "table.pen_up_lift_m: expected a number, got the quoted text \"0.01\"");
}

TEST(ConfigErrors, MappingWhereAListBelongs) {
  const std::string text =
      replaced(base_text(), "limits_rad: [0.0349, 1.5446]", "limits_rad: {min: 0.0349}");
  expect_error(text, mark_of(text, "{min"),
               "joints[3].limits_rad: expected a list of 2 numbers, got a mapping");
}

TEST(ConfigErrors, MissingTopLevelKeyIsReportedAtTheStart) {
  const std::string text = replaced(base_text(), "version: 1\n", "");
  expect_error(text, mark_of(text, "name: nao-right"), "missing required key 'version'");
}

TEST(ConfigErrors, MissingNestedKeyIsReportedAtItsParent) {
  const std::string text = replaced(base_text(), "  pen_up_lift_m: 0.01\n", "");
  expect_error(text, mark_of(text, "table:"), "table: missing required key 'pen_up_lift_m'");
}

TEST(ConfigErrors, MissingJointKeyIsReportedAtTheJoint) {
  const std::string text = replaced(base_text(), "    max_speed_rad_s: 24.6\n", "");
  expect_error(text, mark_of(text, "name: RWristYaw"),
               "joints[4]: missing required key 'max_speed_rad_s'");
}

TEST(ConfigErrors, UnknownKeyListsTheKnownOnes) {
  const std::string text = replaced(base_text(), "  period_s: 0.01", "  perod_s: 0.01");
  expect_error(text, mark_of(text, "perod_s"), "loop: unknown key 'perod_s' (known keys: period_s");
}

TEST(ConfigErrors, UnknownTopLevelKey) {
  const std::string text = base_text() + "colour: blue\n";
  expect_error(text, mark_of(text, "colour"), "unknown key 'colour'");
}

TEST(ConfigErrors, KeyOfAnotherBackendTypeIsUnknown) {
  const std::string text = replaced(base_text(), "  bus: inprocess", "  interface: can0");
  expect_error(text, mark_of(text, "interface: can0"), "backend: unknown key 'interface'");
}

TEST(ConfigErrors, DuplicateKeyNamesTheFirst) {
  const std::string text =
      replaced(base_text(), "  period_s: 0.01", "  period_s: 0.01\n  period_s: 0.02");
  const Mark first = mark_of(text, "period_s");
  expect_error(text, mark_of(text, "period_s: 0.02"),
               "duplicate key 'period_s' (first at line " + std::to_string(first.line) + ")");
}

TEST(ConfigErrors, OutOfRangeValueGivesTheRange) {
  const std::string text = replaced(base_text(), "period_s: 0.01", "period_s: 5");
  expect_error(text, mark_of(text, "5  "), "loop.period_s: 5 is out of range [0.0001, 1]");
}

TEST(ConfigErrors, NegativeSpeedIsOutOfRange) {
  const std::string text = replaced(base_text(), "max_speed_rad_s: 8.27", "max_speed_rad_s: -1");
  expect_error(text, mark_of(text, "-1"), "joints[0].max_speed_rad_s: -1 is out of range");
}

TEST(ConfigErrors, SpeedsNearZeroAreRefusedByALowerBound) {
  // A crawl would make the timed path (and the preflight's samples) explode.
  const std::string text =
      replaced(base_text(), "\nloop:", "\nmotion: {draw_speed_m_s: 1e-9}\nloop:");
  expect_error(text, mark_of(text, "1e-9"),
               "motion.draw_speed_m_s: 1e-09 is out of range [0.001, 10]");
  const std::string joint =
      replaced(base_text(), "max_speed_rad_s: 8.27", "max_speed_rad_s: 0.000001");
  expect_error(joint, mark_of(joint, "0.000001"),
               "joints[0].max_speed_rad_s: 1e-06 is out of range");
}

TEST(ConfigErrors, AnOutputLimitOfZeroIsNotUnlimitedButRefused) {
  const std::string text = replaced(base_text(), "output_limit: 2.0", "output_limit: 0");
  expect_error(text, mark_of(text, "0, derivative"),
               "joints[0].pid.output_limit: 0 is out of range (0, 1000000]");
}

TEST(ConfigErrors, TheFeedbackTimeoutMustComeBeforeTheBackendsOwnFault) {
  // Otherwise the backend's silent-joint fault always fires first: the check is unreachable.
  const std::string text =
      replaced(base_text(), "\nloop:", "\nsafety: {feedback_timeout_cycles: 5}\nloop:");
  expect_error(text, mark_of(text, "5}"),
               "safety.feedback_timeout_cycles (5) must be below backend.silent_cycles (5)");
  const std::string nao = read_file(source("config/nao-v6.yaml"));
  const std::string t2 =
      replaced(nao, "\nsafety:\n", "\nsafety:\n  feedback_timeout_cycles: 7 # here\n");
  expect_error(t2, mark_of(t2, "7 # here"), "must be below backend.missed_packets_fault (5)");
}

TEST(ConfigErrors, NanIsNotFinite) {
  const std::string text = replaced(base_text(), "drawing_height_m: 0.0", "drawing_height_m: .nan");
  expect_error(text, mark_of(text, ".nan"),
               "table.drawing_height_m: expected a finite number, got '.nan'");
}

TEST(ConfigErrors, InfinityIsNotFinite) {
  const std::string text = replaced(base_text(), "{kp: 1.0, ki: 20.0", "{kp: -.inf, ki: 20.0");
  expect_error(text, mark_of(text, "-.inf"), "joints[0].pid.kp: expected a finite number");
}

TEST(ConfigErrors, OverflowingNumberIsNotFinite) {
  const std::string text = replaced(base_text(), "{kp: 1.0, ki: 20.0", "{kp: 1e999, ki: 20.0");
  expect_error(text, mark_of(text, "1e999"), "expected a finite number, got '1e999'");
}

// --- value and cross-field checks ---

TEST(ConfigErrors, ReversedLimits) {
  const std::string text = replaced(base_text(), "[0.0349, 1.5446]", "[1.5446, 0.0349]");
  expect_error(text, mark_of(text, "[1.5446"), "lower limit must be below the upper limit");
}

TEST(ConfigErrors, BadLimitsDoNotCascadeIntoTheHeldAngle) {
  const std::string text =
      replaced(base_text(), "limits_rad: [-1.8239, 1.8239]", "limits_rad: wide");
  expect_error(text, mark_of(text, "wide"), "joints[4].limits_rad: expected a list of 2 numbers");
}

TEST(ConfigErrors, UnknownArmModelListsTheChoices) {
  const std::string text = replaced(base_text(), "model: nao_right_arm_reduced ", "model: scara ");
  expect_error(text, mark_of(text, "scara"),
               "arm.model: expected one of nao_right_arm_reduced, nao_right_arm_reduced_paper, "
               "nao_right_arm_5dof; got 'scara'");
}

TEST(ConfigErrors, JointNamesAreFreeOffTheNao) {
  // The model goes by place in the chain; a CAN arm names its joints as its builder likes.
  std::string text = replaced(base_text(), "name: RShoulderPitch", "name: base_yaw");
  text = replaced(text, "name: RElbowRoll", "name: elbow");
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  if (!cfg) FAIL(d.format_all().c_str());
  STRCMP_EQUAL("base_yaw", cfg->joints[0].name.c_str());
  LONGS_EQUAL(3, cfg->layout().driven[2]);
}

TEST(ConfigErrors, ReducedModelNeedsElbowYawAtZero) {
  const std::string text = replaced(base_text(), "hold_rad: 0.0                   # the reduced",
                                    "hold_rad: 0.3                   # the reduced");
  expect_error(text, mark_of(text, "name: RElbowYaw"),
               "joints[2].hold_rad: the reduced model is exact only with the elbow yaw held at 0");
}

TEST(ConfigErrors, DrivenJointCannotBeHeld) {
  const std::string text = replaced(base_text(), "    max_speed_rad_s: 7.19\n",
                                    "    max_speed_rad_s: 7.19\n    hold_rad: 0.1\n");
  expect_error(text, mark_of(text, "name: RShoulderRoll"),
               "joints[1]: RShoulderRoll (the shoulder roll) is driven by model "
               "nao_right_arm_reduced; it cannot have a hold_rad");
}

TEST(ConfigErrors, HeldAngleOutsideLimits) {
  const std::string text = replaced(base_text(), "hold_rad: 0.0                   # does not",
                                    "hold_rad: 2.0                   # does not");
  expect_error(text, mark_of(text, "2.0   "), "joints[4].hold_rad: the held angle lies outside");
}

TEST(ConfigErrors, VirtualClockNeedsTheInProcessBus) {
  const std::string text = replaced(base_text(), "bus: inprocess", "bus: vcan0");
  expect_error(text, mark_of(text, "clock: virtual", 7),
               "loop.clock: 'virtual' needs a simulation in this process");
}

TEST(ConfigErrors, CalibrationNeedsExactlyOneSource) {
  const std::string text =
      replaced(base_text(), "  table_to_robot:", "  point_pairs: []\n  table_to_robot:");
  Diagnostics d("t.yaml");
  CHECK_FALSE(parse_robot_config(text, d).has_value());
  STRCMP_CONTAINS("calibration: expected exactly one of", d.format_all().c_str());
}

TEST(ConfigErrors, SingularTransform) {
  const std::string text =
      replaced(base_text(), "- [0.0, 0.0, 1.0, -0.050]", "- [0.0, 0.0, 0.0, -0.050]");
  expect_error(text, mark_of(text, "- [0.0, 1.0"),
               "calibration.table_to_robot: the 3x3 part is singular");
}

TEST(ConfigErrors, FourPointMethodNeedsFourPairs) {
  const std::string cal =
      "calibration:\n"
      "  method: four-point\n"
      "  point_pairs:\n"
      "    - {table: [0, 0, 0], robot: [0.065, -0.04, -0.05]}\n"
      "    - {table: [0.1, 0, 0], robot: [0.065, -0.14, -0.05]}\n"
      "    - {table: [0, 0.1, 0], robot: [0.165, -0.04, -0.05]}\n";
  const std::string text = with_calibration(cal);
  expect_error(text, mark_of(text, "- {table: [0, 0, 0]", 0),
               "calibration.point_pairs: method four-point needs exactly 4 point pairs, got 3");
}

TEST(ConfigErrors, PointPairsAreRead) {
  const std::string cal =
      "calibration:\n"
      "  method: rigid\n"
      "  point_pairs:\n"
      "    - {table: [0, 0, 0], robot: [0.065, -0.04, -0.05]}\n"
      "    - {table: [0.1, 0, 0], robot: [0.065, -0.14, -0.05]}\n"
      "    - {table: [0, 0.1, 0], robot: [0.165, -0.04, -0.05]}\n"
      "    - {table: [0.1, 0.1, 0], robot: [0.165, -0.14, -0.05]}\n";
  const std::string text = with_calibration(cal);
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  if (!cfg) FAIL(d.format_all().c_str());
  LONGS_EQUAL(4, cfg->calibration.point_pairs.size());
  CHECK(cfg->calibration.method == kin::CalibrationMethod::rigid);
  DOUBLES_EQUAL(0.165, cfg->calibration.point_pairs[3].robot_m[0], 0);
  CHECK_FALSE(cfg->calibration.table_to_robot.has_value());
}

TEST(ConfigErrors, OverrunWindowSmallerThanThreshold) {
  const std::string text = replaced(base_text(), "window_cycles: 100", "window_cycles: 3");
  expect_error(text, mark_of(text, "window_cycles: 3}", 15),
               "loop.overrun.window_cycles: must be at least fault_after");
}

TEST(ConfigErrors, UnsupportedVersion) {
  const std::string text = replaced(base_text(), "version: 1", "version: 2");
  expect_error(text, Mark{mark_of(text, "version: 2").line, 10}, "unsupported config version 2");
}

TEST(ConfigErrors, EmptyFile) {
  Diagnostics d("t.yaml");
  CHECK_FALSE(parse_robot_config("", d).has_value());
  STRCMP_EQUAL("t.yaml: the file is empty; expected a mapping\n", d.format_all().c_str());
}

TEST(ConfigErrors, TopLevelListIsNotAConfig) {
  expect_error("- a\n- b\n", Mark{1, 1}, "expected a mapping at the top level, got a list");
}

TEST(ConfigErrors, SecondDocumentIsRejected) {
  const std::string text = base_text() + "---\nversion: 1\n";
  expect_error(text, mark_of(text, "---"), "expected a single YAML document");
}

TEST(ConfigErrors, MissingFileNamesTheFileAndReason) {
  Diagnostics d("/nonexistent/robot.yaml");
  CHECK_FALSE(load_robot_config("/nonexistent/robot.yaml", d).has_value());
  STRCMP_EQUAL("/nonexistent/robot.yaml: cannot open: No such file or directory\n",
               d.format_all().c_str());
}

TEST(ConfigErrors, SeveralMistakesAreAllReported) {
  std::string text = replaced(base_text(), "period_s: 0.01", "period_s: fast");
  text = replaced(text, "pen_up_lift_m: 0.01", "pen_up_lift_m: -1");
  text = replaced(text, "kd: 0.0,", "kd: x,");
  Diagnostics d("t.yaml");
  CHECK_FALSE(parse_robot_config(text, d).has_value());
  LONGS_EQUAL(3, d.errors().size());
}

TEST(ConfigErrors, AliasesResolveToTheAnchoredValue) {
  std::string text = replaced(base_text(), "pid: {kp: 1.0, ki: 20.0, kd: 0.0, integral_limit: 0.6",
                              "pid: &shoulder {kp: 7.0, ki: 20.0, kd: 0.0, integral_limit: 0.6");
  // second joint reuses the first's gains
  const auto second = text.find("pid:", text.find("name: RShoulderRoll"));
  const auto eol = text.find('\n', second);
  text.replace(second, eol - second, "pid: *shoulder");
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  if (!cfg) FAIL(d.format_all().c_str());
  DOUBLES_EQUAL(7.0, cfg->joint("RShoulderRoll")->pid.kp, 0);
}

// ---- the NAO set-ups ----

TEST(ConfigErrors, JointStiffnessInZeroToOne) {
  const std::string text = replaced(nao_v6_text(), "stiffness: 0.8 ", "stiffness: -0.1 ");
  expect_error(text, mark_of(text, "-0.1"), "joints[0].stiffness");
}

TEST(ConfigErrors, MotionRulesAndJointAccelerationsAreReadAndBounded) {
  const std::string text =
      replaced(replaced(base_text(), "\nloop:",
                        "\nmotion: {corner_tolerance_m: 0.00002, short_hop_m: 0.004, "
                        "short_hop_height_m: 0.002}\nloop:"),
               "max_speed_rad_s: 8.27", "max_speed_rad_s: 8.27\n    max_accel_rad_s2: 40");
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
  DOUBLES_EQUAL(2e-5, cfg->motion.corner_tolerance_m, 0);
  DOUBLES_EQUAL(0.004, cfg->motion.short_hop_m, 0);
  DOUBLES_EQUAL(0.002, cfg->motion.short_hop_height_m, 0);
  DOUBLES_EQUAL(40, cfg->joints[0].max_accel_rad_s2, 0);
  DOUBLES_EQUAL(0, cfg->joints[1].max_accel_rad_s2, 0);  // not given: not limited
  const std::string loose =
      replaced(base_text(), "\nloop:", "\nmotion: {corner_tolerance_m: 0.002}\nloop:");
  expect_error(loose, mark_of(loose, "corner_tolerance_m: 0.002", 20),
               "motion.corner_tolerance_m: 0.002 is out of range [1e-06, 0.001]");
  const std::string zero = replaced(base_text(), "max_speed_rad_s: 8.27",
                                    "max_speed_rad_s: 8.27\n    max_accel_rad_s2: 0");
  expect_error(zero, mark_of(zero, "0\n    pid"), "joints[0].max_accel_rad_s2: 0 is out of range");
}

TEST(ConfigErrors, FeedforwardAndTheJointModelsAreReadAndBounded) {
  // The loopback set-up has both: its lead and gains, and the shoulder pitch's weight.
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(base_text(), d);
  CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
  DOUBLES_EQUAL(0.015, cfg->feedforward.lead_s, 0);
  DOUBLES_EQUAL(1.0, cfg->feedforward.inertia, 0);
  DOUBLES_EQUAL(0.004, cfg->joints[0].model.inertia_kg_m2, 0);
  DOUBLES_EQUAL(0.24, cfg->joints[0].model.gravity_nm, 0);
  DOUBLES_EQUAL(0, cfg->joints[1].model.gravity_nm, 0);
  // Without the block every term is off.
  const std::string off = drop_line(base_text(), "feedforward: {");
  auto none = parse_robot_config(off, d);
  CHECK_TEXT(none.has_value(), d.format_all().c_str());
  const FeedforwardConfig& ff = none->feedforward;
  CHECK(ff.lead_s == 0 && ff.inertia == 0 && ff.friction == 0 && ff.gravity == 0);
  // Bad values name their key, line and column.
  const std::string lead = replaced(base_text(), "lead_s: 0.015", "lead_s: 0.5");
  expect_error(lead, mark_of(lead, "lead_s: 0.5", 8),
               "feedforward.lead_s: 0.5 is out of range [0, 0.2]");
  const std::string gain = replaced(base_text(), "friction: 1.0", "friction: -1");
  expect_error(gain, mark_of(gain, "friction: -1", 10), "feedforward.friction");
  const std::string typo = replaced(base_text(), "gravity: 1.0}", "gravity: 1.0, lag: 2}");
  expect_error(typo, mark_of(typo, "lag: 2"), "lag");
  const std::string model =
      replaced(base_text(), "model: {inertia_kg_m2: 0.004,", "model: {inertia_kg_m2: -0.004,");
  expect_error(model, mark_of(model, "-0.004"), "joints[0].model.inertia_kg_m2");
}
