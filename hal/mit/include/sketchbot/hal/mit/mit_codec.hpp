// The "MIT mini-cheetah" actuator protocol (Ben Katz's firmware; CubeMars AK "MIT mode";
// Damiao's MIT mode): bit-exact packing of commands, replies and the special frames.
// The protocol as we rely on it, and its sources: docs/can.md.
//
// Command, host → actuator, standard id = actuator id, 8 bytes, big-endian bit fields:
//   p 16 bit | v 12 | kp 12 | kd 12 | t_ff 12
// Reply, actuator → host (standard id = the host id, often 0), 6..8 bytes:
//   byte 0 actuator id | p 16 | v 12 | t 12 | variant bytes 6, 7
// Scaling (per field): u = trunc((x − min)·(2^bits − 1)/(max − min)), x = u·(max − min)/(2^bits −
// 1) + min. The ranges must equal what the actuator is configured with; they come from the config,
// never from constants here. The host always clamps to the range before encoding (Katz's firmware
// does not), and reports which fields it clamped.
//
// Every function here is real-time safe: no allocation, no exceptions, bounded time.
#pragma once

#include <cstdint>

#include "sketchbot/hal/can/frame.hpp"

namespace sketchbot::hal::mit {

using can::Frame;

/// A closed range [min, max], min < max.
struct Range {
  double min = 0;
  double max = 0;
};

/// The ranges an MIT actuator maps its fields onto. kp and kd are 0..500 and 0..5 on every
/// actuator documented; p, v and t differ by model (docs/can.md lists several).
struct MitRanges {
  Range position_rad{-12.5, 12.5};
  Range velocity_rad_s{-65, 65};
  Range kp{0, 500};
  Range kd{0, 5};
  Range torque_nm{-18, 18};
};

/// Which firmware's reply layout bytes 0, 6 and 7 follow.
enum class MitVariant : std::uint8_t {
  katz,      ///< byte 0 id; byte 6 (DLC 7) a voltage-type value over 0..40
  cubemars,  ///< byte 0 id; byte 6 temperature (°C), byte 7 error code (0 none … 6)
  damiao,    ///< byte 0 = status << 4 | id[3:0]; byte 6 MOSFET °C, byte 7 rotor °C
};

/// Bits set in EncodeResult::clamped for fields that lay outside their range.
enum ClampBits : std::uint8_t {
  kClampedPosition = 1,
  kClampedVelocity = 2,
  kClampedKp = 4,
  kClampedKd = 8,
  kClampedTorque = 16
};

struct MitCommand {
  double position_rad = 0;
  double velocity_rad_s = 0;
  double kp = 0;  ///< N·m/rad
  double kd = 0;  ///< N·m·s/rad
  double torque_nm = 0;
};

struct EncodeResult {
  bool ok = false;           ///< false: a field was NaN or infinite; the frame is untouched
  std::uint8_t clamped = 0;  ///< ClampBits of the fields that were clamped
};

/// Packs a command for actuator `can_id` (11-bit). NaN/inf fields are refused, never sent.
EncodeResult encode_command(std::uint32_t can_id, const MitCommand& cmd, const MitRanges& r,
                            Frame& out) noexcept;

/// Unpacks a command (what the actuator sees). False unless a standard 8-byte data frame.
bool decode_command(const Frame& f, const MitRanges& r, MitCommand& out) noexcept;

struct MitReply {
  std::uint8_t motor_id = 0;  ///< byte 0 (damiao: its low nibble)
  std::uint16_t raw_position = 0;
  std::uint16_t raw_velocity = 0;
  std::uint16_t raw_torque = 0;
  double position_rad = 0;
  double velocity_rad_s = 0;
  double torque_nm = 0;  ///< CubeMars calls the field current; it is scaled by the torque range
  // Variant extras; has_* says whether the frame carried them.
  bool has_temperature = false;
  double temperature_c = 0;  ///< cubemars: driver; damiao: MOSFET
  bool has_rotor_temperature = false;
  double rotor_temperature_c = 0;
  bool has_error_code = false;
  std::uint8_t error_code = 0;  ///< cubemars: 0 none, 1 over-temperature, 2 over-current, ...
  bool has_status = false;
  std::uint8_t status = 0;  ///< damiao: 0 disabled, 1 enabled, 8..0xE faults
  bool has_voltage = false;
  double voltage_v = 0;  ///< katz byte 6 over 0..40
  /// True when p or v sits at an end of its code range (all zeros or all ones): the value
  /// is the range's edge, not a measurement. (A torque at its edge can be genuine.)
  [[nodiscard]] bool saturated() const noexcept;
};

enum class DecodeStatus : std::uint8_t {
  ok,
  error_frame,  ///< an error frame, not a reply
  remote_frame,
  extended_id,  ///< MIT replies use standard ids
  bad_length,   ///< DLC outside 6..8
};
const char* to_string(DecodeStatus s) noexcept;

DecodeStatus decode_reply(const Frame& f, const MitRanges& r, MitVariant v, MitReply& out) noexcept;

/// Packs a reply (what a simulated actuator sends), in the variant's layout, with DLC 8.
/// Non-finite values encode as 0, which is what a Cortex-M float→int conversion gives.
void encode_reply(std::uint32_t reply_id, const MitReply& reply, const MitRanges& r, MitVariant v,
                  Frame& out) noexcept;

/// The special frames: bytes 0..6 = 0xFF, byte 7 = the command.
enum class MitSpecial : std::uint8_t {
  enter_motor_mode = 0xFC,
  exit_motor_mode = 0xFD,
  set_zero = 0xFE,     ///< Katz honours it only outside motor mode (send exit first)
  clear_error = 0xFB,  ///< Damiao
};
const char* to_string(MitSpecial s) noexcept;
Frame make_special(std::uint32_t can_id, MitSpecial s) noexcept;
/// True and `out` set when `f` is one of the special frames (any 8-byte frame that matches
/// the pattern is one, as the firmware treats it).
bool classify_special(const Frame& f, MitSpecial& out) noexcept;

/// The scaling itself, exposed for tests and tools. Clamps; NaN gives 0.
std::uint32_t float_to_uint(double x, Range r, int bits) noexcept;
double uint_to_float(std::uint32_t u, Range r, int bits) noexcept;
/// One LSB of a field: (max − min)/(2^bits − 1).
double lsb(Range r, int bits) noexcept;

}  // namespace sketchbot::hal::mit
