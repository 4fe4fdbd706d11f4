#include "sketchbot/hal/canopen/cia402_settings.hpp"

#include <cmath>
#include <numbers>

namespace sketchbot::hal::canopen {
namespace {

using config::MapReader;
using config::Need;
using config::Node;
using config::Reader;

constexpr config::Choice<Cia402Mode> kModes[] = {{"csp", Cia402Mode::csp},
                                                 {"cst", Cia402Mode::cst}};
constexpr config::Choice<FaultReset> kFaultReset[] = {{"never", FaultReset::never},
                                                      {"on_activate", FaultReset::on_activate}};
constexpr config::Choice<std::int16_t> kHostLoss[] = {
    {"fault", 1}, {"disable_voltage", 2}, {"quick_stop", 3}};
constexpr double kMaxAngle_rad = 4 * std::numbers::pi;

}  // namespace

namespace {

// One joint's drive: its node id, transmission and units; a node id given twice, and a range
// past the drive's 32-bit position, are reported at the joint.
Cia402JointSpec read_drive_joint(MapReader& m, const config::JointConfig& j, std::size_t i,
                                 std::string_view type, const Cia402Options& o,
                                 config::Diagnostics& diag) {
  const std::string path = Reader::item_path("joints", i);
  Cia402JointSpec spec;
  spec.name = j.name;
  spec.min_rad = j.min_rad;
  spec.max_rad = j.max_rad;
  spec.max_speed_rad_s = j.max_speed_rad_s;
  if (!m.integer("node_id", spec.node, 1, kMaxNode) && !m.has("node_id")) {
    diag.error(j.mark, path + ": backend " + std::string(type) +
                           " with protocol cia402 needs a node_id (1..127) for every joint");
  }
  config::read_direction(m, "direction", spec.direction);
  m.number_above("gear_ratio", spec.gear_ratio, 0.0, 1e4);
  m.number("offset_rad", spec.offset_rad, -kMaxAngle_rad, kMaxAngle_rad);
  m.number_above("counts_per_rad", spec.counts_per_rad, 0.0, 1e9);
  spec.velocity_units_per_rad_s = spec.counts_per_rad;
  m.number_above("velocity_units_per_rad_s", spec.velocity_units_per_rad_s, 0.0, 1e9);
  m.number_above("following_error_rad", spec.following_error_rad, 0.0, 10.0);
  for (std::size_t k = 0; k < o.joints.size(); ++k) {
    if (o.joints[k].node == spec.node && m.has("node_id")) {
      diag.error(j.mark, path + ".node_id: " + std::to_string(spec.node) +
                             " is already the node id of " + o.joints[k].name);
    }
  }
  // The joint's whole range must fit the drive's 32-bit position.
  const double reach =
      spec.counts_per_rad * (spec.gear_ratio * std::fmax(std::abs(j.min_rad), std::abs(j.max_rad)) +
                             std::abs(spec.offset_rad));
  if (reach >= 2147483647.0) {
    diag.error(j.mark, path +
                           ".counts_per_rad: the joint's limits exceed the drive's 32-bit "
                           "position range");
  }
  return spec;
}

// The bus block: mode, fault reset, the host's node and heartbeat, the timeouts. Returns the
// mark the timing checks report at.
config::Mark read_bus(config::SetupReader& setup, Cia402ArmSettings& s) {
  Cia402Options& o = s.drives;
  config::Mark hb_mark{1, 1};
  if (MapReader* b = setup.backend()) {
    b->choice<Cia402Mode>("mode", o.mode, kModes);
    b->choice<FaultReset>("fault_reset", o.fault_reset, kFaultReset);
    b->boolean("offsets", o.offsets);
    b->integer("host_node_id", o.host_node, 1, kMaxNode);
    b->integer("host_heartbeat_ms", o.host_heartbeat_ms, 1, 10000);
    if (const Node* v = b->integer("heartbeat_timeout_ms", o.heartbeat_timeout_ms, 1, 65535)) {
      hb_mark = v->mark;
    } else {
      hb_mark = b->mark();
    }
    b->integer("drive_heartbeat_ms", o.drive_heartbeat_ms, 0, 65535);
    b->integer("drive_heartbeat_timeout_ms", o.drive_heartbeat_timeout_ms, 1, 65535);
    b->integer("following_error_timeout_ms", o.following_error_timeout_ms, 0, 65535);
    b->choice<std::int16_t>("on_host_loss", o.abort_connection_option, kHostLoss);
    b->integer("silent_cycles", o.silent_cycles, 1, 1000);
    double t = 0.002;
    if (b->number_above("reply_timeout_s", t, 0.0, 1.0)) {
      o.reply_timeout_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    }
    t = 0.05;
    if (b->number_above("sdo_timeout_s", t, 0.0, 10.0)) {
      o.sdo_timeout_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    }
    t = 2.0;
    if (b->number_above("boot_timeout_s", t, 0.0, 60.0)) {
      o.boot_timeout_ns = static_cast<std::int64_t>(std::llround(t * 1e9));
    }
    b->number("bitrate_bit_s", o.bitrate_bit_s, 1e4, 1e6);
    b->string("record_candump", s.record_candump);
  }
  return hb_mark;
}

// The node ids and the heartbeats and timeouts against each other and the loop period.
void check_timing(const config::RobotConfig& cfg, const Cia402Options& o, config::Mark hb_mark,
                  config::Diagnostics& diag) {
  for (const Cia402JointSpec& j : o.joints) {
    if (j.node == o.host_node) {
      diag.error(hb_mark, "backend.host_node_id: " + std::to_string(o.host_node) + " is also " +
                              j.name + "'s node id");
    }
  }
  const double period_ms = cfg.loop.period_s * 1e3;
  if (o.host_heartbeat_ms + 1e-9 < period_ms) {
    diag.error(hb_mark,
               "backend.host_heartbeat_ms: the host sends its heartbeat from the loop, "
               "at most once a cycle (" +
                   std::to_string(period_ms) + " ms)");
  }
  // The drive must not give up between two heartbeats, and a cycle late is not a loss.
  if (o.heartbeat_timeout_ms < 2 * o.host_heartbeat_ms ||
      o.heartbeat_timeout_ms < o.host_heartbeat_ms + period_ms) {
    diag.error(hb_mark, "backend.heartbeat_timeout_ms: " + std::to_string(o.heartbeat_timeout_ms) +
                            " ms must be at least twice host_heartbeat_ms (" +
                            std::to_string(o.host_heartbeat_ms) +
                            " ms) and one loop period more than it");
  }
  if (o.drive_heartbeat_ms > 0 && o.drive_heartbeat_timeout_ms < 2 * o.drive_heartbeat_ms) {
    diag.error(hb_mark,
               "backend.drive_heartbeat_timeout_ms must be at least twice "
               "drive_heartbeat_ms");
  }
  if (static_cast<double>(o.reply_timeout_ns) * 1e-9 > 0.8 * cfg.loop.period_s) {
    diag.error(hb_mark,
               "backend.reply_timeout_s: the TPDOs' wait must fit in 80 % of the loop "
               "period");
  }
  if (diag.ok()) {
    config::check_feedback_timeout_below(diag, cfg, o.silent_cycles, "backend.silent_cycles");
  }
}

}  // namespace

Cia402ArmSettings read_cia402_settings(config::SetupReader& setup, std::string_view type) {
  Cia402ArmSettings s;
  Cia402Options& o = s.drives;
  const config::RobotConfig& cfg = setup.config();
  config::Diagnostics& diag = setup.diag();
  o.period_s = cfg.loop.period_s;
  const auto joints = setup.joints();
  for (std::size_t i = 0; i < joints.size(); ++i)
    o.joints.push_back(read_drive_joint(joints[i], cfg.joints[i], i, type, o, diag));
  const config::Mark hb_mark = read_bus(setup, s);
  check_timing(cfg, o, hb_mark, diag);
  return s;
}

}  // namespace sketchbot::hal::canopen
