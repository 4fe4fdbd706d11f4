// The robot config loader: every shipped config loads; every kind of error names its place.
#include <CppUTest/TestHarness.h>

#include <cmath>

#include <filesystem>
#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/nao_geometry.hpp"
#include "support/process.hpp"

using namespace sketchbot::config;
using sketchbot::test::read_file;
using sketchbot::test::source;

namespace {

namespace hal = sketchbot::hal;
namespace kin = sketchbot::kinematics;

// A whole set-up as the tests read it: config/'s sections, and the backend's settings.
struct Loaded : RobotConfig {
  hal::backends::BackendSettings settings;
};
std::optional<Loaded> loaded(std::optional<hal::backends::Setup> s) {
  if (!s) return std::nullopt;
  Loaded l;
  static_cast<RobotConfig&>(l) = std::move(s->robot);
  l.settings = std::move(s->backend);
  return l;
}
std::optional<Loaded> parse_robot_config(std::string_view text, Diagnostics& d) {
  return loaded(hal::backends::parse_setup(text, d));
}
std::optional<Loaded> load_robot_config(const std::string& path, Diagnostics& d) {
  return loaded(hal::backends::load_setup(path, d));
}

std::string base_text() {
  return read_file(source("config/loopback.yaml"));
}

// Replaces the first occurrence of `from` (which must occur) by `to`.
std::string replaced(std::string text, const std::string& from, const std::string& to) {
  const auto pos = text.find(from);
  if (pos == std::string::npos) FAIL(("test set-up: '" + from + "' not in the text").c_str());
  text.replace(pos, from.size(), to);
  return text;
}

// The shipped config with its calibration block replaced by `block`.
// The text without the (first) line containing `needle`.
std::string drop_line(std::string text, const std::string& needle) {
  const auto pos = text.find(needle);
  if (pos == std::string::npos) FAIL(("test set-up: '" + needle + "' not in the text").c_str());
  const auto start = text.rfind('\n', pos) + 1;
  const auto end = text.find('\n', pos);
  text.erase(start, end - start + 1);
  return text;
}

std::string with_calibration(const std::string& block) {
  std::string text = base_text();
  const auto from = text.find("\ncalibration:") + 1;
  const auto to = text.find("\nloop:");
  text.replace(from, to - from, block);
  return text;
}

// 1-based line and column of the first occurrence of `needle` (plus `skip` characters).
Mark mark_of(const std::string& text, const std::string& needle, int skip = 0) {
  const auto pos = text.find(needle);
  if (pos == std::string::npos) FAIL(("test set-up: '" + needle + "' not in the text").c_str());
  Mark m{1, 1};
  for (std::size_t i = 0; i < pos + static_cast<std::size_t>(skip); ++i) {
    if (text[i] == '\n') {
      ++m.line;
      m.column = 1;
    } else {
      ++m.column;
    }
  }
  return m;
}

// The text must fail with exactly one error, at `at`, whose message contains `part`; the
// formatted form must start with t.yaml:LINE:COL.
void expect_error(const std::string& text, Mark at, const std::string& part) {
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(text, d);
  CHECK_FALSE(cfg.has_value());
  if (d.errors().size() != 1) FAIL(("expected one error, got:\n" + d.format_all()).c_str());
  const Diagnostic& e = d.errors().front();
  const std::string formatted = d.format(e);
  if (e.mark.line != at.line || e.mark.column != at.column ||
      formatted.find(part) == std::string::npos) {
    const std::string want = "t.yaml:" + std::to_string(at.line) + ":" + std::to_string(at.column) +
                             ": ...'" + part + "'...";
    FAIL(("want " + want + "\n got " + formatted).c_str());
  }
  const std::string prefix =
      "t.yaml:" + std::to_string(at.line) + ":" + std::to_string(at.column) + ": ";
  CHECK(formatted.rfind(prefix, 0) == 0);
}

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

TEST(ConfigErrors, ReplySlotsMustFitInTheLoopPeriod) {
  // Five joints answer on reply id 0: five slots of 2 ms = 10 ms, the whole 10 ms period.
  const std::string text =
      replaced(base_text(), "reply_timeout_s: 0.0015", "reply_timeout_s: 0.002");
  expect_error(text, mark_of(text, "0.002  "),
               "backend.reply_timeout_s: 5 reply slots x 0.002 s = 10 ms do not fit in 80 % of "
               "the 10 ms loop period (RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, "
               "RWristYaw share reply id 0)");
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

TEST(ConfigErrors, DuplicateCanId) {
  const std::string text = replaced(base_text(), "can_id: 5", "can_id: 2");
  expect_error(text, mark_of(text, "name: RWristYaw"),
               "joints[4].can_id: 2 is already the id of RShoulderRoll");
}

TEST(ConfigErrors, CanIdBeyondStandardRange) {
  const std::string text = replaced(base_text(), "can_id: 5", "can_id: 0x800");
  expect_error(text, mark_of(text, "0x800"), "joints[4].can_id: 2048 is out of range [0, 2047]");
}

TEST(ConfigErrors, VirtualClockNeedsTheInProcessBus) {
  const std::string text = replaced(base_text(), "bus: inprocess", "bus: vcan0");
  expect_error(text, mark_of(text, "clock: virtual", 7),
               "loop.clock: 'virtual' needs a simulation in this process");
}

TEST(ConfigErrors, SocketcanNeedsAnInterface) {
  std::string text =
      replaced(base_text(), "  type: loopback\n  bus: inprocess", "  type: socketcan");
  text = drop_line(text, "sim_substep_s");
  text = replaced(text, "clock: virtual", "clock: real");
  expect_error(text, mark_of(text, "\nbackend:", 1), "backend: missing required key 'interface'");
}

TEST(ConfigErrors, BadInterfaceName) {
  std::string text = replaced(base_text(), "  type: loopback\n  bus: inprocess",
                              "  type: socketcan\n  interface: a/very/long/name0");
  text = drop_line(text, "sim_substep_s");
  text = replaced(text, "clock: virtual", "clock: real");
  expect_error(text, mark_of(text, "a/very"), "backend.interface: 'a/very/long/name0' is not a");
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

TEST(ConfigErrors, CanJointsNeedTheirActuator) {
  std::string text =
      replaced(base_text(), "    actuator: *sim_actuator\n    sim: {inertia_kg_m2: 0.0002",
               "    sim: {inertia_kg_m2: 0.0002");
  expect_error(text, mark_of(text, "- name: RWristYaw", 2),
               "joints[4]: backend loopback needs the joint's 'actuator'");
}

TEST(ConfigErrors, LoopbackJointsNeedTheirSimBlock) {
  const std::string text = drop_line(base_text(), "sim: {inertia_kg_m2: 0.0002");
  expect_error(text, mark_of(text, "- name: RWristYaw", 2),
               "joints[4]: backend loopback simulates every joint; give its 'sim' block");
}

TEST(ConfigErrors, ActuatorRangeMustHoldTheJointsMotion) {
  // RShoulderPitch moves ±2.0857 rad; 11 rad off zero that reaches 13.09 rad.
  const std::string text =
      replaced(base_text(), "    can_id: 1\n", "    can_id: 1\n    offset_rad: 11\n");
  expect_error(text, mark_of(text, "- name: RShoulderPitch", 2),
               "joints[0].actuator.position_rad: the joint's limits map to actuator angles "
               "[8.914, 13.09] rad, which the range [-12.5, 12.5] does not contain");
}

TEST(ConfigErrors, ActuatorVariantIsOneOfTheKnownOnes) {
  // The block is an alias used by all five joints: each joint's use is reported, all at the
  // anchor's line and column.
  const std::string text = replaced(base_text(), "variant: cubemars", "variant: robstride");
  Diagnostics d("t.yaml");
  CHECK_FALSE(parse_robot_config(text, d).has_value());
  LONGS_EQUAL(5, d.errors().size());
  const Mark at = mark_of(text, "robstride");
  for (std::size_t i = 0; i < 5; ++i) {
    const Diagnostic& e = d.errors()[i];
    CHECK(e.mark.line == at.line && e.mark.column == at.column);
    const std::string want = "joints[" + std::to_string(i) +
                             "].actuator.variant: expected one of katz, cubemars, damiao; got "
                             "'robstride'";
    CHECK(d.format(e).find(want) != std::string::npos);
  }
}

TEST(ConfigErrors, SimNeedsAPositiveInertia) {
  const std::string text = replaced(base_text(), "inertia_kg_m2: 0.001,", "inertia_kg_m2: 0,");
  expect_error(text, mark_of(text, "0, viscous"), "joints[2].sim.inertia_kg_m2:");
}

TEST(ConfigErrors, BackendCanKeysAreChecked) {
  const std::string text = replaced(base_text(), "silent_cycles: 5 ", "silent_cycles: 0 ");
  expect_error(text, mark_of(text, "silent_cycles: 0", 15),
               "backend.silent_cycles: 0 is out of range [1, 1000]");
}

TEST_GROUP(ConfigCan){};

TEST(ConfigCan, ReadsActuatorAndSimBlocks) {
  Diagnostics d("t.yaml");
  auto cfg = parse_robot_config(base_text(), d);
  if (!cfg) FAIL(d.format_all().c_str());
  const auto& o = std::get<hal::loopback::LoopbackOptions>(cfg->settings);
  const hal::mit::MitJointSpec& j = o.mit.joints[0];
  STRCMP_EQUAL("AK60-6", j.model.c_str());
  CHECK(j.variant == sketchbot::hal::mit::MitVariant::cubemars);
  DOUBLES_EQUAL(-45, j.ranges.velocity_rad_s.min, 0);
  DOUBLES_EQUAL(500, j.ranges.kp.max, 0);  // default
  LONGS_EQUAL(5, o.sim_joints.size());
  DOUBLES_EQUAL(0.24, o.sim_joints[0].params.gravity_nm, 0);
  LONGS_EQUAL(4096, o.sim_joints[0].params.encoder_counts_per_rev);
  DOUBLES_EQUAL(1.0, o.sim_joints[0].initial_position_rad, 0);
  // No initial_rad: the joint's hold_rad (RElbowYaw: 0).
  DOUBLES_EQUAL(0.0, o.sim_joints[2].initial_position_rad, 0);
  LONGS_EQUAL(5, o.mit.silent_cycles);
  DOUBLES_EQUAL(0.001, o.sim_substep_s, 0);
}

TEST(ConfigCan, ShippedCanConfigsLoad) {
  for (const char* f : {"config/can-arm.yaml", "config/vcan-hil.yaml"}) {
    Diagnostics d(f);
    auto cfg = load_robot_config(std::string(SKETCHBOT_SOURCE_DIR) + "/" + f, d);
    if (!cfg) FAIL(d.format_all().c_str());
  }
}

// ---- the NAO set-ups ----

namespace {
std::string nao_v6_text() {
  return read_file(source("config/nao-v6.yaml"));
}
}  // namespace

TEST(ConfigErrors, NaoOtherJointsMustBeNaoJoints) {
  const std::string text =
      replaced(nao_v6_text(), "other_joints: {}", "other_joints: {HeadYaw: 0.3, LThumb: 0.2}");
  expect_error(text, mark_of(text, "LThumb"), "backend.other_joints.LThumb: not a NAO joint");
}

TEST(ConfigErrors, NaoOtherJointStiffnessInZeroToOne) {
  const std::string text =
      replaced(nao_v6_text(), "other_joints: {}", "other_joints: {HeadYaw: 1.5}");
  expect_error(text, mark_of(text, "HeadYaw: 1.5", 9),
               "backend.other_joints.HeadYaw: 1.5 is out of range");
}

TEST(ConfigErrors, JointStiffnessInZeroToOne) {
  const std::string text = replaced(nao_v6_text(), "stiffness: 0.8 ", "stiffness: -0.1 ");
  expect_error(text, mark_of(text, "-0.1"), "joints[0].stiffness");
}

TEST(ConfigErrors, NaoDcmLinkIsFakeOrNaoqi) {
  std::string text = read_file(source("config/nao-v5.yaml"));
  text = replaced(text, "link: naoqi", "link: qi");
  expect_error(text, mark_of(text, "link: qi", 6), "backend.dcm.link: expected one of fake, naoqi");
}

TEST(ConfigErrors, LolaCannotRunOnAVirtualClock) {
  const std::string text = replaced(nao_v6_text(), "clock: real ", "clock: virtual");
  expect_error(text, mark_of(text, "clock: virtual", 7),
               "loop.clock: 'virtual' needs a simulation");
}

TEST_GROUP(NaoConfigs){};

TEST(NaoConfigs, BothShippedNaoSetUpsLoad) {
  for (const char* f : {"config/nao-v6.yaml", "config/nao-v5.yaml"}) {
    Diagnostics d(f);
    const auto cfg = load_robot_config(source(f), d);
    CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
    CHECK(hal::backends::backend_type(cfg->settings) == "nao");
    DOUBLES_EQUAL(0.8, cfg->joints[0].stiffness, 0);
    DOUBLES_EQUAL(1.0, std::get<hal::nao::NaoSettings>(cfg->settings).lola.arm.ramp_s, 0);
  }
}

TEST(NaoConfigs, JointsOutOfChainOrder) {
  std::string text = replaced(nao_v6_text(), "name: RShoulderRoll", "name: RTMP");
  text = replaced(text, "name: RShoulderPitch", "name: RShoulderRoll");
  text = replaced(text, "name: RTMP", "name: RShoulderPitch");
  Diagnostics d("t.yaml");
  CHECK_FALSE(parse_robot_config(text, d).has_value());
  LONGS_EQUAL(2, d.errors().size());
  const Mark first = mark_of(text, "- name: RShoulderRoll", 2);
  LONGS_EQUAL(first.line, d.errors()[0].mark.line);
  LONGS_EQUAL(first.column, d.errors()[0].mark.column);
  STRCMP_CONTAINS("joints[0].name: expected 'RShoulderPitch' here", d.errors()[0].message.c_str());
}

TEST_GROUP(Cia402Settings){};

namespace {
std::string cia402_text() {
  return read_file(source("config/cia402-loopback.yaml"));
}
}  // namespace

TEST(Cia402Settings, ValuesAreReadIntoTheDrivesOptions) {
  Diagnostics d("t.yaml");
  auto s = hal::backends::parse_setup(cia402_text(), d);
  if (!s) FAIL(d.format_all().c_str());
  const auto* c = hal::backends::cia402_options(*s);
  CHECK(c != nullptr);
  CHECK(c->simulate);
  STRCMP_EQUAL("inprocess", c->bus.c_str());
  LONGS_EQUAL(3, c->drives.joints.size());
  LONGS_EQUAL(3, c->drives.joints[2].node);
  DOUBLES_EQUAL(10430.378, c->drives.joints[0].counts_per_rad, 1e-9);
  DOUBLES_EQUAL(0.1, c->drives.joints[1].following_error_rad, 1e-12);
  LONGS_EQUAL(127, c->drives.host_node);
  LONGS_EQUAL(50, c->drives.heartbeat_timeout_ms);
  LONGS_EQUAL(3, c->drives.abort_connection_option);
  CHECK(c->drives.mode == hal::canopen::Cia402Mode::csp);
  LONGS_EQUAL(3, c->sim_drives.size());
  DOUBLES_EQUAL(0.8, c->sim_drives[0].initial_rad, 1e-12);
  STRCMP_EQUAL("loopback", std::string(hal::backends::backend_type(s->backend)).c_str());
}

TEST(Cia402Settings, AMissingNodeIdIsReportedAtTheJoint) {
  const std::string text = drop_line(cia402_text(), "    node_id: 2");
  expect_error(text, mark_of(text, "name: shoulder"),
               "joints[1]: backend loopback with protocol cia402 needs a node_id (1..127)");
}

TEST(Cia402Settings, ADuplicateNodeIdIsNamed) {
  const std::string text = replaced(cia402_text(), "    node_id: 3", "    node_id: 1");
  expect_error(text, mark_of(text, "name: elbow"),
               "joints[2].node_id: 1 is already the node id of base_yaw");
}

TEST(Cia402Settings, TheHostsNodeIdMustNotBeADrives) {
  const std::string text = replaced(cia402_text(), "  host_node_id: 127", "  host_node_id: 2");
  expect_error(text, mark_of(text, "50          # each drive's consumer"),
               "backend.host_node_id: 2 is also shoulder's node id");
}

TEST(Cia402Settings, AHeartbeatTimeoutShorterThanTwoHeartbeatsIsRefused) {
  const std::string text =
      replaced(cia402_text(), "  heartbeat_timeout_ms: 50", "  heartbeat_timeout_ms: 30");
  expect_error(text, mark_of(text, "30          # each drive's consumer"),
               "backend.heartbeat_timeout_ms: 30 ms must be at least twice host_heartbeat_ms");
}

TEST(Cia402Settings, AnUnknownModeAndAnMitKeyAreNamed) {
  std::string text = replaced(cia402_text(), "  mode: csp", "  mode: pp");
  expect_error(text, mark_of(text, "pp  "), "backend.mode: expected one of csp, cst; got 'pp'");
  text = replaced(cia402_text(), "    node_id: 1\n", "    node_id: 1\n    can_id: 1\n");
  expect_error(text, mark_of(text, "can_id"), "can_id");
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
  expect_error(loose, mark_of(loose, "0.002}"),
               "motion.corner_tolerance_m: 0.002 is out of range [1e-06, 0.001]");
  const std::string zero = replaced(base_text(), "max_speed_rad_s: 8.27",
                                    "max_speed_rad_s: 8.27\n    max_accel_rad_s2: 0");
  expect_error(zero, mark_of(zero, "0\n    pid"), "joints[0].max_accel_rad_s2: 0 is out of range");
}

TEST(NaoConfigs, TheRestPoseIsReadWithItsWaypoints) {
  Diagnostics d("nao-v6.yaml");
  const auto cfg = parse_robot_config(nao_v6_text(), d);
  CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
  LONGS_EQUAL(5, cfg->safety.rest_pose_rad.size());
  DOUBLES_EQUAL(1.45, cfg->safety.rest_pose_rad[0], 0);
  LONGS_EQUAL(2, cfg->safety.rest_via_rad.size());
  CHECK(std::isnan(cfg->safety.rest_via_rad[0][0]));  // the first waypoint moves only the elbow
  DOUBLES_EQUAL(1.54, cfg->safety.rest_via_rad[0][3], 0);
  DOUBLES_EQUAL(2.0, cfg->safety.stiffness_ramp_down_s, 0);
  const auto& arm = std::get<hal::nao::NaoSettings>(cfg->settings).lola.arm;
  DOUBLES_EQUAL(2.0, arm.ramp_down_s, 0);
  DOUBLES_EQUAL(0.4, arm.ramp_down_from, 0);
}

TEST(NaoConfigs, ABadRestPoseIsRefusedWhereItIsWritten) {
  const std::string rest = "rest_pose: {RShoulderPitch: 1.45, ";
  const std::string outside = replaced(nao_v6_text(), rest, "rest_pose: {RShoulderPitch: 2.5, ");
  expect_error(outside, mark_of(outside, "2.5, "),
               "safety.rest_pose.RShoulderPitch: the angle lies outside the joint's limits");
  const std::string unknown = replaced(nao_v6_text(), rest, "rest_pose: {LShoulderPitch: 1.45, ");
  expect_error(unknown, mark_of(unknown, "LShoulderPitch: 1.45"),
               "safety.rest_pose.LShoulderPitch: not a joint of this set-up");
  const std::string missing = replaced(nao_v6_text(), rest, "rest_pose: {");
  expect_error(missing, mark_of(missing, "{RShoulderRoll: -0.10"),
               "every joint needs a rest angle; missing: RShoulderPitch");
  const std::string via = replaced(nao_v6_text(), "- {RElbowRoll: 1.54}", "- {RElbowRoll: 3.0}");
  expect_error(via, mark_of(via, "3.0}"), "safety.rest_via[0].RElbowRoll: the angle lies outside");
}

TEST(NaoConfigs, JointOffsetsNameTheSetUpsJoints) {
  const std::string t = replaced(nao_v6_text(), "joint_offsets_rad: {}",
                                 "joint_offsets_rad: {RShoulderPitch: 0.01, HeadYaw: 0.02}");
  expect_error(t, mark_of(t, "HeadYaw: 0.02"),
               "backend.joint_offsets_rad.HeadYaw: not a joint of this set-up");
  const std::string good =
      replaced(nao_v6_text(), "joint_offsets_rad: {}", "joint_offsets_rad: {RElbowRoll: -0.01}");
  Diagnostics d("t.yaml");
  const auto cfg = parse_robot_config(good, d);
  CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
  DOUBLES_EQUAL(-0.01, std::get<hal::nao::NaoSettings>(cfg->settings).lola.arm.offset_rad[3], 0);
}
