// The NAO backends' settings (hal/nao/nao_settings) as a set-up reads them: the shipped set-ups,
// the joints, the rest pose, the DCM link, and every error at its place.
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"
#include "support/setup_text.hpp"

using namespace sketchbot::config;
using namespace sketchbot::test;

namespace hal = sketchbot::hal;

TEST_GROUP(NaoSettings){};

TEST(NaoSettings, NaoOtherJointsMustBeNaoJoints) {
  const std::string text =
      replaced(nao_v6_text(), "other_joints: {}", "other_joints: {HeadYaw: 0.3, LThumb: 0.2}");
  expect_error(text, mark_of(text, "LThumb"), "backend.other_joints.LThumb: not a NAO joint");
}

TEST(NaoSettings, NaoOtherJointStiffnessInZeroToOne) {
  const std::string text =
      replaced(nao_v6_text(), "other_joints: {}", "other_joints: {HeadYaw: 1.5}");
  expect_error(text, mark_of(text, "HeadYaw: 1.5", 9),
               "backend.other_joints.HeadYaw: 1.5 is out of range");
}

TEST(NaoSettings, NaoDcmLinkIsFakeOrNaoqi) {
  std::string text = read_file(source("config/nao-v5.yaml"));
  text = replaced(text, "link: naoqi", "link: qi");
  expect_error(text, mark_of(text, "link: qi", 6), "backend.dcm.link: expected one of fake, naoqi");
}

TEST(NaoSettings, LolaCannotRunOnAVirtualClock) {
  const std::string text = replaced(nao_v6_text(), "clock: real ", "clock: virtual");
  expect_error(text, mark_of(text, "clock: virtual", 7),
               "loop.clock: 'virtual' needs a simulation");
}

TEST(NaoSettings, BothShippedNaoSetUpsLoad) {
  for (const char* f : {"config/nao-v6.yaml", "config/nao-v5.yaml"}) {
    Diagnostics d(f);
    const auto cfg = load_robot_config(source(f), d);
    CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
    CHECK(hal::backends::backend_type(cfg->settings) == "nao");
    DOUBLES_EQUAL(0.8, cfg->joints[0].stiffness, 0);
    DOUBLES_EQUAL(1.0, std::get<hal::nao::NaoSettings>(cfg->settings).lola.arm.ramp_s, 0);
  }
}

TEST(NaoSettings, JointsOutOfChainOrder) {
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

TEST(NaoSettings, TheRestPoseIsReadWithItsWaypoints) {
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

TEST(NaoSettings, ABadRestPoseIsRefusedWhereItIsWritten) {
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

TEST(NaoSettings, JointOffsetsNameTheSetUpsJoints) {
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

TEST(NaoSettings, TheGearsFrictionIsReadAndBounded) {
  const std::string from = "    pen_mass_kg: 0.010";
  const std::string good =
      replaced(nao_v6_text(), from, "    friction_nm: [0.03, 0.026, 0, 0.035, 0]\n" + from);
  Diagnostics d("t.yaml");
  const auto cfg = parse_robot_config(good, d);
  CHECK_TEXT(cfg.has_value(), d.format_all().c_str());
  const auto& arm = std::get<hal::nao::NaoSettings>(cfg->settings).lola.arm;
  DOUBLES_EQUAL(0.035, arm.friction_nm[3], 0);
  DOUBLES_EQUAL(0.0, arm.friction_nm[2], 0);
  const std::string bad =
      replaced(nao_v6_text(), from, "    friction_nm: [0.03, 2, 0, 0.035, 0]\n" + from);
  expect_error(bad, mark_of(bad, "[0.03, 2"),
               "backend.gravity_feedforward.friction_nm: each friction (RShoulderPitch … "
               "RWristYaw) is in [0, 1] N·m");
}
