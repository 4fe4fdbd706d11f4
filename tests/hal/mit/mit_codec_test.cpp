// The MIT codec against worked examples (can-protocols.md §3.1) and vectors from an
// independent implementation (a Python transcription of the documented scaling).
#include <CppUTest/TestHarness.h>

#include <cmath>
#include <random>
#include <string>

#include "sketchbot/hal/mit/mit_codec.hpp"

using namespace sketchbot::hal::can;
using namespace sketchbot::hal::mit;

namespace {
MitRanges ak80_9() {
  MitRanges r;
  r.position_rad = {-12.5, 12.5};
  r.velocity_rad_s = {-50, 50};
  r.torque_nm = {-18, 18};
  return r;
}
}  // namespace

TEST_GROUP(MitCodec){};

TEST(MitCodec, ZeroCommandMatchesTheWorkedExample) {
  MitRanges r;  // defaults: P ±12.5, V ±65, T ±18
  Frame f{};
  const EncodeResult res = encode_command(1, MitCommand{}, r, f);
  CHECK(res.ok);
  LONGS_EQUAL(0, res.clamped);
  STRCMP_EQUAL("001#7FFF7FF0000007FF", to_text(f).c_str());
}

TEST(MitCodec, CommandsMatchAnIndependentEncoderByteForByte) {
  Frame f{};
  CHECK(encode_command(0x12, MitCommand{1.0, -2.0, 50, 1.2, 0.5}, ak80_9(), f).ok);
  STRCMP_EQUAL("012#8A3C7AD1993D6838", to_text(f).c_str());
  CHECK(encode_command(0x7FF, MitCommand{-3.2, 10.0, 0, 0.05, -4.0}, ak80_9(), f).ok);
  STRCMP_EQUAL("7FF#5F3B999000028638", to_text(f).c_str());
}

TEST(MitCodec, ZeroPositionDecodesOneHalfLsbLow) {
  const Range p{-12.5, 12.5};
  LONGS_EQUAL(32767, float_to_uint(0.0, p, 16));
  DOUBLES_EQUAL(-1.9e-4, uint_to_float(32767, p, 16), 1e-5);
  DOUBLES_EQUAL(3.8e-4, lsb(p, 16), 1e-5);
}

TEST(MitCodec, RangeEndsEncodeToTheCodeEnds) {
  const Range v{-50, 50};
  LONGS_EQUAL(0, float_to_uint(-50, v, 12));
  LONGS_EQUAL(4095, float_to_uint(50, v, 12));
  DOUBLES_EQUAL(50.0, uint_to_float(4095, v, 12), 1e-12);
}

TEST(MitCodec, CommandRoundTripsWithinOneLsb) {
  const MitRanges r = ak80_9();
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  auto in = [&](Range x) { return x.min + (x.max - x.min) * u(rng); };
  for (int i = 0; i < 20000; ++i) {
    const MitCommand c{in(r.position_rad), in(r.velocity_rad_s), in(r.kp), in(r.kd),
                       in(r.torque_nm)};
    Frame f{};
    CHECK(encode_command(3, c, r, f).ok);
    MitCommand d{};
    CHECK(decode_command(f, r, d));
    CHECK(std::abs(d.position_rad - c.position_rad) <= lsb(r.position_rad, 16));
    CHECK(std::abs(d.velocity_rad_s - c.velocity_rad_s) <= lsb(r.velocity_rad_s, 12));
    CHECK(std::abs(d.kp - c.kp) <= lsb(r.kp, 12));
    CHECK(std::abs(d.kd - c.kd) <= lsb(r.kd, 12));
    CHECK(std::abs(d.torque_nm - c.torque_nm) <= lsb(r.torque_nm, 12));
  }
}

TEST(MitCodec, ReplyRoundTripsWithinOneLsbInEveryVariant) {
  const MitRanges r = ak80_9();
  for (MitVariant v : {MitVariant::katz, MitVariant::cubemars, MitVariant::damiao}) {
    MitReply in;
    in.motor_id = 5;
    in.position_rad = 2.345;
    in.velocity_rad_s = -7.5;
    in.torque_nm = 3.25;
    in.temperature_c = 41;
    in.rotor_temperature_c = 55;
    in.error_code = 2;
    in.status = 1;
    in.voltage_v = 24;
    Frame f{};
    encode_reply(0, in, r, v, f);
    MitReply out;
    LONGS_EQUAL(static_cast<int>(DecodeStatus::ok), static_cast<int>(decode_reply(f, r, v, out)));
    LONGS_EQUAL(5, out.motor_id);
    CHECK(std::abs(out.position_rad - in.position_rad) <= lsb(r.position_rad, 16));
    CHECK(std::abs(out.velocity_rad_s - in.velocity_rad_s) <= lsb(r.velocity_rad_s, 12));
    CHECK(std::abs(out.torque_nm - in.torque_nm) <= lsb(r.torque_nm, 12));
  }
}

TEST(MitCodec, ReplyVariantsDecodeTheirExtraBytes) {
  const MitRanges r = ak80_9();
  // CubeMars, DLC 8: id 2, temperature 35 °C, error 1 (over-temperature).
  Frame f = make_frame(0, {0x02, 0x80, 0x00, 0x80, 0x08, 0x00, 35, 1});
  MitReply m;
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::ok);
  LONGS_EQUAL(2, m.motor_id);
  CHECK(m.has_temperature && m.has_error_code);
  DOUBLES_EQUAL(35, m.temperature_c, 0);
  LONGS_EQUAL(1, m.error_code);
  // The same bytes as Damiao: status in the high nibble of byte 0, two temperatures.
  f.data[0] = 0x13;
  CHECK(decode_reply(f, r, MitVariant::damiao, m) == DecodeStatus::ok);
  LONGS_EQUAL(3, m.motor_id);
  CHECK(m.has_status);
  LONGS_EQUAL(1, m.status);
  CHECK(m.has_rotor_temperature);
  DOUBLES_EQUAL(1, m.rotor_temperature_c, 0);
  // CubeMars as documented, DLC 6: no extras.
  f.len = 6;
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::ok);
  CHECK(!m.has_temperature && !m.has_error_code);
  // Katz, DLC 7: byte 6 over 0..40.
  f.len = 7;
  f.data[6] = 255;
  CHECK(decode_reply(f, r, MitVariant::katz, m) == DecodeStatus::ok);
  CHECK(m.has_voltage);
  DOUBLES_EQUAL(40.0, m.voltage_v, 1e-12);
}

TEST(MitCodec, MalformedRepliesAreRefusedWithTheReason) {
  const MitRanges r;
  MitReply m;
  Frame f = make_frame(0, {1, 2, 3, 4, 5});
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::bad_length);
  f = make_frame(0, {});
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::bad_length);
  f = make_frame(0, {1, 2, 3, 4, 5, 6, 7, 8});
  f.len = 9;  // not a legal classic length
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::bad_length);
  f.len = 8;
  f.can_id = 0x100 | CAN_EFF_FLAG;
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::extended_id);
  f.can_id = 0x000 | CAN_RTR_FLAG;
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::remote_frame);
  f.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  CHECK(decode_reply(f, r, MitVariant::cubemars, m) == DecodeStatus::error_frame);
  STRCMP_EQUAL("a length outside 6..8 bytes", to_string(DecodeStatus::bad_length));
}

TEST(MitCodec, HostClampsAndSaysWhichFields) {
  const MitRanges r = ak80_9();
  Frame f{};
  const EncodeResult res = encode_command(1, MitCommand{20.0, -99, 600, 2.0, 18.0}, r, f);
  CHECK(res.ok);
  LONGS_EQUAL(kClampedPosition | kClampedVelocity | kClampedKp, res.clamped);
  MitCommand d{};
  CHECK(decode_command(f, r, d));
  DOUBLES_EQUAL(12.5, d.position_rad, 1e-12);
  DOUBLES_EQUAL(-50, d.velocity_rad_s, 1e-12);
  DOUBLES_EQUAL(500, d.kp, 1e-12);
  DOUBLES_EQUAL(18, d.torque_nm, 1e-12);  // exactly at the end: not clamped
}

TEST(MitCodec, NonFiniteCommandsAreNeverSent) {
  Frame f = make_frame(0x55, {9, 9});
  for (double bad : {std::nan(""), double{INFINITY}, -double{INFINITY}}) {
    const EncodeResult res = encode_command(1, MitCommand{0, 0, 0, 0, bad}, MitRanges{}, f);
    CHECK(!res.ok);
    STRCMP_EQUAL("055#0909", to_text(f).c_str());  // untouched
  }
}

TEST(MitCodec, SpecialFramesAreByteExactAndRecognised) {
  STRCMP_EQUAL("001#FFFFFFFFFFFFFFFC",
               to_text(make_special(1, MitSpecial::enter_motor_mode)).c_str());
  STRCMP_EQUAL("002#FFFFFFFFFFFFFFFD",
               to_text(make_special(2, MitSpecial::exit_motor_mode)).c_str());
  STRCMP_EQUAL("003#FFFFFFFFFFFFFFFE", to_text(make_special(3, MitSpecial::set_zero)).c_str());
  STRCMP_EQUAL("004#FFFFFFFFFFFFFFFB", to_text(make_special(4, MitSpecial::clear_error)).c_str());
  MitSpecial s{};
  CHECK(classify_special(make_special(1, MitSpecial::set_zero), s));
  CHECK(s == MitSpecial::set_zero);
  Frame cmd{};
  CHECK(encode_command(1, MitCommand{}, MitRanges{}, cmd).ok);
  CHECK(!classify_special(cmd, s));
  Frame short_one = make_frame(1, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFC});
  CHECK(!classify_special(short_one, s));
}

TEST(MitCodec, NanEncodesAsZeroCodeAndReadsAsSaturated) {
  MitReply in;
  in.position_rad = std::nan("");
  in.velocity_rad_s = std::nan("");
  Frame f{};
  encode_reply(0, in, MitRanges{}, MitVariant::cubemars, f);
  MitReply out;
  CHECK(decode_reply(f, MitRanges{}, MitVariant::cubemars, out) == DecodeStatus::ok);
  LONGS_EQUAL(0, out.raw_position);
  CHECK(out.saturated());
  in.position_rad = 1.0;
  in.velocity_rad_s = 0.5;
  encode_reply(0, in, MitRanges{}, MitVariant::cubemars, f);
  CHECK(decode_reply(f, MitRanges{}, MitVariant::cubemars, out) == DecodeStatus::ok);
  CHECK(!out.saturated());
}
