// The CiA 402 drives' settings (hal/canopen/cia402_settings) as a set-up reads them.
#include <CppUTest/TestHarness.h>

#include <string>

#include "sketchbot/hal/backends/setup.hpp"
#include "support/process.hpp"
#include "support/setup_text.hpp"

using namespace sketchbot::config;
using namespace sketchbot::test;

namespace hal = sketchbot::hal;

TEST_GROUP(Cia402Settings){};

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
