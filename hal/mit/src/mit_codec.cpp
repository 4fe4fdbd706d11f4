#include "sketchbot/hal/mit/mit_codec.hpp"

#include <cmath>

namespace sketchbot::hal::mit {

using can::is_error;
using can::is_extended;
using can::is_remote;
namespace {

constexpr std::uint32_t max_code(int bits) noexcept {
  return (1u << bits) - 1u;
}

// Clamps x into r, setting `bit` in `clamped` when it had to.
double clamp_into(double x, Range r, std::uint8_t bit, std::uint8_t& clamped) noexcept {
  if (x < r.min) {
    clamped |= bit;
    return r.min;
  }
  if (x > r.max) {
    clamped |= bit;
    return r.max;
  }
  return x;
}

}  // namespace

std::uint32_t float_to_uint(double x, Range r, int bits) noexcept {
  if (!(x == x)) return 0;  // NaN
  if (x < r.min) x = r.min;
  if (x > r.max) x = r.max;
  const double u = (x - r.min) * static_cast<double>(max_code(bits)) / (r.max - r.min);
  const auto code = static_cast<std::uint32_t>(u);  // truncates, as the firmware does
  return code > max_code(bits) ? max_code(bits) : code;
}

double uint_to_float(std::uint32_t u, Range r, int bits) noexcept {
  return static_cast<double>(u) * (r.max - r.min) / static_cast<double>(max_code(bits)) + r.min;
}

double lsb(Range r, int bits) noexcept {
  return (r.max - r.min) / static_cast<double>(max_code(bits));
}

const char* to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::ok:
      return "ok";
    case DecodeStatus::error_frame:
      return "an error frame, not a reply";
    case DecodeStatus::remote_frame:
      return "a remote (RTR) frame, not a reply";
    case DecodeStatus::extended_id:
      return "an extended (29-bit) id; MIT replies use standard ids";
    case DecodeStatus::bad_length:
      return "a length outside 6..8 bytes";
  }
  return "?";
}

const char* to_string(MitSpecial s) noexcept {
  switch (s) {
    case MitSpecial::enter_motor_mode:
      return "enter motor mode";
    case MitSpecial::exit_motor_mode:
      return "exit motor mode";
    case MitSpecial::set_zero:
      return "set zero";
    case MitSpecial::clear_error:
      return "clear error";
  }
  return "?";
}

EncodeResult encode_command(std::uint32_t can_id, const MitCommand& cmd, const MitRanges& r,
                            Frame& out) noexcept {
  EncodeResult res;
  if (!std::isfinite(cmd.position_rad) || !std::isfinite(cmd.velocity_rad_s) ||
      !std::isfinite(cmd.kp) || !std::isfinite(cmd.kd) || !std::isfinite(cmd.torque_nm)) {
    return res;
  }
  const std::uint32_t p =
      float_to_uint(clamp_into(cmd.position_rad, r.position_rad, kClampedPosition, res.clamped),
                    r.position_rad, 16);
  const std::uint32_t v =
      float_to_uint(clamp_into(cmd.velocity_rad_s, r.velocity_rad_s, kClampedVelocity, res.clamped),
                    r.velocity_rad_s, 12);
  const std::uint32_t kp =
      float_to_uint(clamp_into(cmd.kp, r.kp, kClampedKp, res.clamped), r.kp, 12);
  const std::uint32_t kd =
      float_to_uint(clamp_into(cmd.kd, r.kd, kClampedKd, res.clamped), r.kd, 12);
  const std::uint32_t t = float_to_uint(
      clamp_into(cmd.torque_nm, r.torque_nm, kClampedTorque, res.clamped), r.torque_nm, 12);
  out = Frame{};
  out.can_id = can_id & CAN_SFF_MASK;
  out.len = 8;
  out.data[0] = static_cast<std::uint8_t>(p >> 8);
  out.data[1] = static_cast<std::uint8_t>(p & 0xFF);
  out.data[2] = static_cast<std::uint8_t>(v >> 4);
  out.data[3] = static_cast<std::uint8_t>(((v & 0xF) << 4) | (kp >> 8));
  out.data[4] = static_cast<std::uint8_t>(kp & 0xFF);
  out.data[5] = static_cast<std::uint8_t>(kd >> 4);
  out.data[6] = static_cast<std::uint8_t>(((kd & 0xF) << 4) | (t >> 8));
  out.data[7] = static_cast<std::uint8_t>(t & 0xFF);
  res.ok = true;
  return res;
}

bool decode_command(const Frame& f, const MitRanges& r, MitCommand& out) noexcept {
  if (is_error(f) || is_remote(f) || is_extended(f) || f.len != 8) return false;
  const std::uint8_t* d = f.data;
  const std::uint32_t p = (std::uint32_t{d[0]} << 8) | d[1];
  const std::uint32_t v = (std::uint32_t{d[2]} << 4) | (d[3] >> 4);
  const std::uint32_t kp = ((std::uint32_t{d[3]} & 0xF) << 8) | d[4];
  const std::uint32_t kd = (std::uint32_t{d[5]} << 4) | (d[6] >> 4);
  const std::uint32_t t = ((std::uint32_t{d[6]} & 0xF) << 8) | d[7];
  out.position_rad = uint_to_float(p, r.position_rad, 16);
  out.velocity_rad_s = uint_to_float(v, r.velocity_rad_s, 12);
  out.kp = uint_to_float(kp, r.kp, 12);
  out.kd = uint_to_float(kd, r.kd, 12);
  out.torque_nm = uint_to_float(t, r.torque_nm, 12);
  return true;
}

bool MitReply::saturated() const noexcept {
  return raw_position == 0 || raw_position == 0xFFFF || raw_velocity == 0 || raw_velocity == 0xFFF;
}

DecodeStatus decode_reply(const Frame& f, const MitRanges& r, MitVariant variant,
                          MitReply& out) noexcept {
  if (is_error(f)) return DecodeStatus::error_frame;
  if (is_remote(f)) return DecodeStatus::remote_frame;
  if (is_extended(f)) return DecodeStatus::extended_id;
  if (f.len < 6 || f.len > 8) return DecodeStatus::bad_length;
  const std::uint8_t* d = f.data;
  out = MitReply{};
  out.raw_position = static_cast<std::uint16_t>((d[1] << 8) | d[2]);
  out.raw_velocity = static_cast<std::uint16_t>((d[3] << 4) | (d[4] >> 4));
  out.raw_torque = static_cast<std::uint16_t>(((d[4] & 0xF) << 8) | d[5]);
  out.position_rad = uint_to_float(out.raw_position, r.position_rad, 16);
  out.velocity_rad_s = uint_to_float(out.raw_velocity, r.velocity_rad_s, 12);
  out.torque_nm = uint_to_float(out.raw_torque, r.torque_nm, 12);
  switch (variant) {
    case MitVariant::katz:
      out.motor_id = d[0];
      if (f.len >= 7) {
        out.has_voltage = true;
        out.voltage_v = uint_to_float(d[6], Range{0, 40}, 8);
      }
      break;
    case MitVariant::cubemars:
      out.motor_id = d[0];
      if (f.len >= 7) {
        out.has_temperature = true;
        out.temperature_c = static_cast<double>(static_cast<std::int8_t>(d[6]));
      }
      if (f.len >= 8) {
        out.has_error_code = true;
        out.error_code = d[7];
      }
      break;
    case MitVariant::damiao:
      out.motor_id = d[0] & 0x0F;
      out.has_status = true;
      out.status = static_cast<std::uint8_t>(d[0] >> 4);
      if (f.len >= 7) {
        out.has_temperature = true;
        out.temperature_c = d[6];
      }
      if (f.len >= 8) {
        out.has_rotor_temperature = true;
        out.rotor_temperature_c = d[7];
      }
      break;
  }
  return DecodeStatus::ok;
}

void encode_reply(std::uint32_t reply_id, const MitReply& reply, const MitRanges& r,
                  MitVariant variant, Frame& out) noexcept {
  const std::uint32_t p = float_to_uint(reply.position_rad, r.position_rad, 16);
  const std::uint32_t v = float_to_uint(reply.velocity_rad_s, r.velocity_rad_s, 12);
  const std::uint32_t t = float_to_uint(reply.torque_nm, r.torque_nm, 12);
  out = Frame{};
  out.can_id = reply_id & CAN_SFF_MASK;
  out.len = 8;
  out.data[1] = static_cast<std::uint8_t>(p >> 8);
  out.data[2] = static_cast<std::uint8_t>(p & 0xFF);
  out.data[3] = static_cast<std::uint8_t>(v >> 4);
  out.data[4] = static_cast<std::uint8_t>(((v & 0xF) << 4) | (t >> 8));
  out.data[5] = static_cast<std::uint8_t>(t & 0xFF);
  auto byte = [](double x) {
    if (!(x == x) || x < 0) return std::uint8_t{0};
    return x > 255 ? std::uint8_t{255} : static_cast<std::uint8_t>(x);
  };
  switch (variant) {
    case MitVariant::katz:
      out.data[0] = reply.motor_id;
      out.data[6] = static_cast<std::uint8_t>(float_to_uint(reply.voltage_v, Range{0, 40}, 8));
      out.len = 7;
      break;
    case MitVariant::cubemars:
      out.data[0] = reply.motor_id;
      out.data[6] = static_cast<std::uint8_t>(static_cast<std::int8_t>(
          reply.temperature_c < -128 ? -128
                                     : (reply.temperature_c > 127 ? 127 : reply.temperature_c)));
      out.data[7] = reply.error_code;
      break;
    case MitVariant::damiao:
      out.data[0] = static_cast<std::uint8_t>((reply.status << 4) | (reply.motor_id & 0x0F));
      out.data[6] = byte(reply.temperature_c);
      out.data[7] = byte(reply.rotor_temperature_c);
      break;
  }
}

Frame make_special(std::uint32_t can_id, MitSpecial s) noexcept {
  Frame f{};
  f.can_id = can_id & CAN_SFF_MASK;
  f.len = 8;
  for (int i = 0; i < 7; ++i) f.data[i] = 0xFF;
  f.data[7] = static_cast<std::uint8_t>(s);
  return f;
}

bool classify_special(const Frame& f, MitSpecial& out) noexcept {
  if (is_error(f) || is_remote(f) || f.len != 8) return false;
  for (int i = 0; i < 7; ++i) {
    if (f.data[i] != 0xFF) return false;
  }
  switch (f.data[7]) {
    case 0xFB:
    case 0xFC:
    case 0xFD:
    case 0xFE:
      out = static_cast<MitSpecial>(f.data[7]);
      return true;
    default:
      return false;
  }
}

}  // namespace sketchbot::hal::mit
