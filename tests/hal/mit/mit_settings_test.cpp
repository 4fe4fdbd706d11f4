// The MIT arm's settings (hal/mit/mit_settings, hal/mit/sim/sim_settings) as a set-up reads them:
// ids, actuators, sim blocks, interfaces, and every error at its place.
#include <CppUTest/TestHarness.h>

#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"
#include "support/setup_text.hpp"

using namespace sketchbot::config;
using namespace sketchbot::test;

namespace hal = sketchbot::hal;

TEST_GROUP(MitSettings){};

TEST(MitSettings, ReplySlotsMustFitInTheLoopPeriod) {
  // Five joints answer on reply id 0: five slots of 2 ms = 10 ms, the whole 10 ms period.
  const std::string text =
      replaced(base_text(), "reply_timeout_s: 0.0015", "reply_timeout_s: 0.002");
  expect_error(text, mark_of(text, "0.002  "),
               "backend.reply_timeout_s: 5 reply slots x 0.002 s = 10 ms do not fit in 80 % of "
               "the 10 ms loop period (RShoulderPitch, RShoulderRoll, RElbowYaw, RElbowRoll, "
               "RWristYaw share reply id 0)");
}

TEST(MitSettings, DuplicateCanId) {
  const std::string text = replaced(base_text(), "can_id: 5", "can_id: 2");
  expect_error(text, mark_of(text, "name: RWristYaw"),
               "joints[4].can_id: 2 is already the id of RShoulderRoll");
}

TEST(MitSettings, CanIdBeyondStandardRange) {
  const std::string text = replaced(base_text(), "can_id: 5", "can_id: 0x800");
  expect_error(text, mark_of(text, "0x800"), "joints[4].can_id: 2048 is out of range [0, 2047]");
}

TEST(MitSettings, SocketcanNeedsAnInterface) {
  std::string text =
      replaced(base_text(), "  type: loopback\n  bus: inprocess", "  type: socketcan");
  text = drop_line(text, "sim_substep_s");
  text = replaced(text, "clock: virtual", "clock: real");
  expect_error(text, mark_of(text, "\nbackend:", 1), "backend: missing required key 'interface'");
}

TEST(MitSettings, BadInterfaceName) {
  std::string text = replaced(base_text(), "  type: loopback\n  bus: inprocess",
                              "  type: socketcan\n  interface: a/very/long/name0");
  text = drop_line(text, "sim_substep_s");
  text = replaced(text, "clock: virtual", "clock: real");
  expect_error(text, mark_of(text, "a/very"), "backend.interface: 'a/very/long/name0' is not a");
}

TEST(MitSettings, CanJointsNeedTheirActuator) {
  std::string text =
      replaced(base_text(), "    actuator: *sim_actuator\n    sim: {inertia_kg_m2: 0.0002",
               "    sim: {inertia_kg_m2: 0.0002");
  expect_error(text, mark_of(text, "- name: RWristYaw", 2),
               "joints[4]: backend loopback needs the joint's 'actuator'");
}

TEST(MitSettings, LoopbackJointsNeedTheirSimBlock) {
  const std::string text = drop_line(base_text(), "sim: {inertia_kg_m2: 0.0002");
  expect_error(text, mark_of(text, "- name: RWristYaw", 2),
               "joints[4]: backend loopback simulates every joint; give its 'sim' block");
}

TEST(MitSettings, ActuatorRangeMustHoldTheJointsMotion) {
  // RShoulderPitch moves ±2.0857 rad; 11 rad off zero that reaches 13.09 rad.
  const std::string text =
      replaced(base_text(), "    can_id: 1\n", "    can_id: 1\n    offset_rad: 11\n");
  expect_error(text, mark_of(text, "- name: RShoulderPitch", 2),
               "joints[0].actuator.position_rad: the joint's limits map to actuator angles "
               "[8.914, 13.09] rad, which the range [-12.5, 12.5] does not contain");
}

TEST(MitSettings, ActuatorVariantIsOneOfTheKnownOnes) {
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

TEST(MitSettings, SimNeedsAPositiveInertia) {
  const std::string text = replaced(base_text(), "inertia_kg_m2: 0.001,", "inertia_kg_m2: 0,");
  expect_error(text, mark_of(text, "0, viscous"), "joints[2].sim.inertia_kg_m2:");
}

TEST(MitSettings, BackendCanKeysAreChecked) {
  const std::string text = replaced(base_text(), "silent_cycles: 5 ", "silent_cycles: 0 ");
  expect_error(text, mark_of(text, "silent_cycles: 0", 15),
               "backend.silent_cycles: 0 is out of range [1, 1000]");
}

TEST(MitSettings, ReadsActuatorAndSimBlocks) {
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

TEST(MitSettings, ShippedCanConfigsLoad) {
  for (const char* f : {"config/can-arm.yaml", "config/vcan-hil.yaml"}) {
    Diagnostics d(f);
    auto cfg = load_robot_config(std::string(SKETCHBOT_SOURCE_DIR) + "/" + f, d);
    if (!cfg) FAIL(d.format_all().c_str());
  }
}
