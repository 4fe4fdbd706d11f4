// LoLA's packets byte for byte, against msgpack-c (libmsgpack-cxx-dev) as the independent
// reference in both directions, and the parsers on hostile input.
#include <CppUTest/TestHarness.h>

#include <bit>
#include <cmath>
#include <cstring>
#include <string>
#include <vector>

#include "sketchbot/hal/nao/lola_codec.hpp"

#if SKETCHBOT_HAVE_MSGPACK_C
#define MSGPACK_NO_BOOST
#include <msgpack.hpp>
#endif

using namespace sketchbot::hal::nao;

namespace {

// Content known to the test: every value is a function of its place, and none is integral,
// because msgpack-c (the reference) packs an integral float as an int where LoLA sends
// float32.
LolaSensors known_sensors() {
  LolaSensors s;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    const auto f = static_cast<float>(i);
    s.position[i] = 0.01f * f - 0.1234f;
    s.stiffness[i] = 0.04f * f + 0.01f;
    s.temperature[i] = 30.5f + f;
    s.current[i] = 0.001f * f + 0.0005f;
    s.status[i] = static_cast<std::uint8_t>(i % 4);
  }
  s.battery = {0.9f, 128.5f, -1.25f, 31.5f};
  s.accelerometer = {0.1f, -0.2f, -9.81f};
  s.gyroscope = {0.01f, 0.02f, 0.03f};
  s.angles = {0.05f, -0.04f};
  s.sonar = {0.7f, 2.5f};
  for (std::size_t i = 0; i < 8; ++i) s.fsr[i] = 0.125f * static_cast<float>(i) + 0.0625f;
  for (std::size_t i = 0; i < 14; ++i) s.touch[i] = 0.25f + 0.5f * static_cast<float>(i % 2);
  std::strcpy(s.robot_config[0].data(), "P0000074A05S93900031");
  std::strcpy(s.robot_config[1].data(), "6.0.0");
  std::strcpy(s.robot_config[2].data(), "P0000073A07S9AE0003T");
  std::strcpy(s.robot_config[3].data(), "6.0.0");
  return s;
}

template <std::size_t N>
void fill(std::array<float, N>& a, float base) {
  for (std::size_t i = 0; i < N; ++i) a[i] = base + 0.01f * static_cast<float>(i);
}

LolaActuators known_actuators() {
  LolaActuators a;
  for (std::size_t i = 0; i < kJointCount; ++i) {
    a.position[i] = 0.05f * static_cast<float>(i) - 0.6123f;
    a.stiffness[i] = i >= 18 && i <= 22 ? 0.8f : 0.05f;
  }
  fill(a.chest, 0.75f);
  fill(a.l_ear, 0.1f);
  fill(a.l_eye, 0.2f);
  fill(a.l_foot, 0.3f);
  fill(a.r_ear, 0.4f);
  fill(a.r_eye, 0.5f);
  fill(a.r_foot, 0.6f);
  fill(a.skull, 0.7f);
  a.sonar = {true, false};
  return a;
}

std::vector<std::uint8_t> pack(const LolaSensors& s) {
  std::vector<std::uint8_t> b(2048);
  b.resize(pack_sensors(s, b.data(), b.size()));
  return b;
}

float be_float(const std::uint8_t* p) {
  return std::bit_cast<float>(static_cast<std::uint32_t>(p[0]) << 24 |
                              static_cast<std::uint32_t>(p[1]) << 16 |
                              static_cast<std::uint32_t>(p[2]) << 8 | p[3]);
}

}  // namespace

TEST_GROUP(LolaPacketLayout){};

TEST(LolaPacketLayout, SensorPacketIs896BytesOfOldSpecMsgpack) {
  const auto b = pack(known_sensors());
  LONGS_EQUAL(kLolaSensorPacketSize, b.size());
  // By hand, in LoLA's own key order (RobotConfig, Accelerometer, Angles, Battery, Current,
  // FSR, Gyroscope, Position, Sonar, Stiffness, Temperature, Touch, Status): fixmap of 13,
  // then fixstr "RobotConfig" with four fixstr (20, 5, 20, 5 characters).
  LONGS_EQUAL(0x8d, b[0]);
  LONGS_EQUAL(0xab, b[1]);
  CHECK(std::memcmp(&b[2], "RobotConfig", 11) == 0);
  LONGS_EQUAL(0x94, b[13]);
  LONGS_EQUAL(0xb4, b[14]);  // fixstr of 20
  const std::size_t accel = 13 + 1 + 21 + 6 + 21 + 6;
  LONGS_EQUAL(0xad, b[accel]);  // "Accelerometer"
  CHECK(std::memcmp(&b[accel + 1], "Accelerometer", 13) == 0);
  // The keys follow in that order.
  const std::string text(b.begin(), b.end());
  std::size_t last = 0;
  for (const char* k : {"\xad"
                        "Accelerometer",
                        "\xa6"
                        "Angles",
                        "\xa7"
                        "Battery",
                        "\xa7"
                        "Current",
                        "\xa3"
                        "FSR",
                        "\xa9Gyroscope", "\xa8Position", "\xa5Sonar", "\xa9Stiffness",
                        "\xabTemperature", "\xa5Touch", "\xa6Status"}) {
    const std::size_t at = text.find(k);
    CHECK_TEXT(at != std::string::npos && at > last, k);
    last = at;
  }
  // Stiffness: array16 of 25, float32 values.
  const std::size_t sk = text.find("\xa9Stiffness");
  LONGS_EQUAL(0xdc, b[sk + 10]);
  LONGS_EQUAL(0x00, b[sk + 11]);
  LONGS_EQUAL(0x19, b[sk + 12]);
  LONGS_EQUAL(0xca, b[sk + 13]);
  DOUBLES_EQUAL(0.01f, be_float(&b[sk + 14]), 0);
  LONGS_EQUAL(0xca, b[sk + 18]);
  DOUBLES_EQUAL(0.04f * 1.0f + 0.01f, be_float(&b[sk + 19]), 0);
  // Status last: 25 positive fixints, to the packet's end.
  const std::size_t st = text.find("\xa6Status");
  LONGS_EQUAL(0xdc, b[st + 7]);
  for (std::size_t i = 0; i < kJointCount; ++i) LONGS_EQUAL(i % 4, b[st + 10 + i]);
  LONGS_EQUAL(kLolaSensorPacketSize, st + 10 + kJointCount);
}

TEST(LolaPacketLayout, ActuatorPacketIs786Bytes) {
  std::uint8_t b[1024];
  const std::size_t n = pack_actuators(known_actuators(), b, sizeof b);
  LONGS_EQUAL(kLolaActuatorPacketSize, n);
  LONGS_EQUAL(0x8b, b[0]);  // fixmap of 11
  LONGS_EQUAL(0xa8, b[1]);
  CHECK(std::memcmp(&b[2], "Position", 8) == 0);
  DOUBLES_EQUAL(-0.6123f, be_float(&b[14]), 0);
  // Sonar last: fixarray of two booleans.
  LONGS_EQUAL(0x92, b[n - 3]);
  LONGS_EQUAL(0xc3, b[n - 2]);
  LONGS_EQUAL(0xc2, b[n - 1]);
  // A buffer too small packs nothing.
  LONGS_EQUAL(0, pack_actuators(known_actuators(), b, 785));
}

TEST(LolaPacketLayout, RoundTrip) {
  const LolaSensors s = known_sensors();
  const auto b = pack(s);
  LolaSensors back;
  const ParseError e = parse_sensors(b.data(), b.size(), back);
  CHECK_FALSE(e);
  CHECK(back.position == s.position);
  CHECK(back.status == s.status);
  CHECK(back.touch == s.touch);
  STRCMP_EQUAL("P0000073A07S9AE0003T", back.robot_config[2].data());
  LONGS_EQUAL((1u << static_cast<unsigned>(SensorKey::count)) - 1, back.present);
}

#if SKETCHBOT_HAVE_MSGPACK_C
namespace {

template <class A>
void pack_floats(::msgpack::packer<::msgpack::sbuffer>& p, const char* key, const A& a) {
  p.pack(std::string(key));
  p.pack_array(static_cast<std::uint32_t>(a.size()));
  for (float v : a) p.pack_float(v);
}

// The sensor map as msgpack-c packs it, in LoLA's key order.
::msgpack::sbuffer reference_sensors(const LolaSensors& s) {
  ::msgpack::sbuffer buf;
  ::msgpack::packer<::msgpack::sbuffer> p(buf);
  p.pack_map(13);
  p.pack(std::string("RobotConfig"));
  p.pack_array(4);
  for (const auto& c : s.robot_config) p.pack(std::string(c.data()));
  pack_floats(p, "Accelerometer", s.accelerometer);
  pack_floats(p, "Angles", s.angles);
  pack_floats(p, "Battery", s.battery);
  pack_floats(p, "Current", s.current);
  pack_floats(p, "FSR", s.fsr);
  pack_floats(p, "Gyroscope", s.gyroscope);
  pack_floats(p, "Position", s.position);
  pack_floats(p, "Sonar", s.sonar);
  pack_floats(p, "Stiffness", s.stiffness);
  pack_floats(p, "Temperature", s.temperature);
  pack_floats(p, "Touch", s.touch);
  p.pack(std::string("Status"));
  p.pack_array(25);
  for (std::uint8_t v : s.status) p.pack_uint8(v);
  return buf;
}

}  // namespace

TEST_GROUP(LolaAgainstMsgpackC){};

TEST(LolaAgainstMsgpackC, SensorPacketByteForByte) {
  const LolaSensors s = known_sensors();
  const ::msgpack::sbuffer ref = reference_sensors(s);
  const auto ours = pack(s);
  LONGS_EQUAL(kLolaSensorPacketSize, ref.size());
  LONGS_EQUAL(ref.size(), ours.size());
  CHECK(std::memcmp(ref.data(), ours.data(), ref.size()) == 0);
}

TEST(LolaAgainstMsgpackC, ActuatorPacketByteForByte) {
  const LolaActuators a = known_actuators();
  ::msgpack::sbuffer ref;
  ::msgpack::packer<::msgpack::sbuffer> p(ref);
  p.pack_map(11);
  pack_floats(p, "Position", a.position);
  pack_floats(p, "Stiffness", a.stiffness);
  pack_floats(p, "Chest", a.chest);
  pack_floats(p, "LEar", a.l_ear);
  pack_floats(p, "LEye", a.l_eye);
  pack_floats(p, "LFoot", a.l_foot);
  pack_floats(p, "REar", a.r_ear);
  pack_floats(p, "REye", a.r_eye);
  pack_floats(p, "RFoot", a.r_foot);
  pack_floats(p, "Skull", a.skull);
  p.pack(std::string("Sonar"));
  p.pack_array(2);
  p.pack(a.sonar[0]);
  p.pack(a.sonar[1]);
  std::uint8_t ours[1024];
  const std::size_t n = pack_actuators(a, ours, sizeof ours);
  LONGS_EQUAL(kLolaActuatorPacketSize, ref.size());
  LONGS_EQUAL(ref.size(), n);
  CHECK(std::memcmp(ref.data(), ours, n) == 0);
}

TEST(LolaAgainstMsgpackC, MsgpackCReadsOurActuatorMap) {
  const LolaActuators a = known_actuators();
  std::uint8_t ours[1024];
  const std::size_t n = pack_actuators(a, ours, sizeof ours);
  const ::msgpack::object_handle oh = ::msgpack::unpack(reinterpret_cast<const char*>(ours), n);
  const ::msgpack::object& o = oh.get();
  LONGS_EQUAL(::msgpack::type::MAP, o.type);
  LONGS_EQUAL(11, o.via.map.size);
  bool saw_position = false, saw_sonar = false;
  for (std::uint32_t i = 0; i < o.via.map.size; ++i) {
    const std::string key = o.via.map.ptr[i].key.as<std::string>();
    const ::msgpack::object& v = o.via.map.ptr[i].val;
    if (key == "Position") {
      const auto q = v.as<std::vector<float>>();
      LONGS_EQUAL(25, q.size());
      for (std::size_t k = 0; k < 25; ++k) DOUBLES_EQUAL(a.position[k], q[k], 0);
      saw_position = true;
    } else if (key == "Sonar") {
      const auto b = v.as<std::vector<bool>>();
      CHECK(b[0] && !b[1]);
      saw_sonar = true;
    }
  }
  CHECK(saw_position && saw_sonar);
}

TEST(LolaAgainstMsgpackC, WeReadAReorderedMapWithOtherEncodings) {
  // Keys in another order, an unknown key with a nested value, Status as floats (as some
  // sources say LoLA sends it), float64 temperatures, and str8 keys.
  const LolaSensors s = known_sensors();
  ::msgpack::sbuffer buf;
  ::msgpack::packer<::msgpack::sbuffer> p(buf);
  p.pack_map(7);
  p.pack(std::string("Extra"));
  p.pack_map(1);
  p.pack(std::string("nested"));
  p.pack_array(2);
  p.pack(1);
  p.pack(std::string("x"));
  p.pack(std::string("Status"));
  p.pack_array(25);
  for (std::uint8_t v : s.status) p.pack_float(static_cast<float>(v));
  pack_floats(p, "Position", s.position);
  p.pack(std::string("Temperature"));
  p.pack_array(25);
  for (float v : s.temperature) p.pack_double(v);
  pack_floats(p, "Current", s.current);
  // A key of 32+ characters takes str8 even in msgpack-c: a long unknown key.
  p.pack(std::string("AKeyLongerThanThirtyTwoCharacters!!"));
  p.pack(3.5);
  pack_floats(p, "Stiffness", s.stiffness);
  LolaSensors back;
  const ParseError e =
      parse_sensors(reinterpret_cast<const std::uint8_t*>(buf.data()), buf.size(), back);
  CHECK_FALSE(e);
  CHECK(back.position == s.position);
  CHECK(back.status == s.status);
  CHECK(back.temperature == s.temperature);
  CHECK_FALSE(back.has(SensorKey::battery));
}
#endif  // SKETCHBOT_HAVE_MSGPACK_C

TEST_GROUP(LolaParserHostileInput){};

TEST(LolaParserHostileInput, EveryTruncationIsAnError) {
  const auto b = pack(known_sensors());
  for (std::size_t n = 0; n < b.size(); ++n) {
    LolaSensors out;
    const ParseError e = parse_sensors(b.data(), n, out);
    CHECK_TEXT(e, ("truncated at " + std::to_string(n) + " parsed").c_str());
    CHECK(e.error == sketchbot::hal::nao::msgpack::Error::truncated ||
          e.error == sketchbot::hal::nao::msgpack::Error::missing_key);
    CHECK(e.offset <= n);
  }
}

TEST(LolaParserHostileInput, OversizedInputHasTrailingBytes) {
  auto b = pack(known_sensors());
  b.push_back(0xc0);
  LolaSensors out;
  const ParseError e = parse_sensors(b.data(), b.size(), out);
  CHECK(e.error == sketchbot::hal::nao::msgpack::Error::trailing_bytes);
  LONGS_EQUAL(kLolaSensorPacketSize, e.offset);
}

TEST(LolaParserHostileInput, WrongLengthNamesTheKey) {
  // Position with 24 values instead of 25.
  std::uint8_t b[512];
  sketchbot::hal::nao::msgpack::Writer w(b, sizeof b);
  float q[25] = {};
  w.map(1);
  w.float_array("Position", q, 24);
  LolaSensors out;
  const ParseError e = parse_sensors(b, w.size(), out);
  CHECK(e.error == sketchbot::hal::nao::msgpack::Error::bad_length);
  STRCMP_EQUAL("Position", e.key);
}

TEST(LolaParserHostileInput, MissingJointKeyIsNamed) {
  std::uint8_t b[512];
  sketchbot::hal::nao::msgpack::Writer w(b, sizeof b);
  float q[25] = {};
  w.map(1);
  w.float_array("Position", q, 25);
  LolaSensors out;
  const ParseError e = parse_sensors(b, w.size(), out);
  CHECK(e.error == sketchbot::hal::nao::msgpack::Error::missing_key);
  STRCMP_EQUAL("Stiffness", e.key);
}

TEST(LolaParserHostileInput, NaNAndReservedBytes) {
  LolaSensors s = known_sensors();
  s.position[3] = std::nanf("");
  const auto b = pack(s);
  LolaSensors out;
  CHECK(parse_sensors(b.data(), b.size(), out).error ==
        sketchbot::hal::nao::msgpack::Error::not_finite);
  auto c = pack(known_sensors());
  const std::string text(c.begin(), c.end());
  c[text.find("\xa9Stiffness") + 13] = 0xc1;  // the first Stiffness value's type byte
  CHECK(parse_sensors(c.data(), c.size(), out).error ==
        sketchbot::hal::nao::msgpack::Error::reserved_type);
  const std::uint8_t not_a_map[] = {0x93, 0x01, 0x02, 0x03};
  CHECK(parse_sensors(not_a_map, sizeof not_a_map, out).error ==
        sketchbot::hal::nao::msgpack::Error::bad_type);
}

TEST(LolaParserHostileInput, DeepNestingIsBounded) {
  std::vector<std::uint8_t> b = {0x81, 0xa1, 'X'};
  for (int i = 0; i < 100; ++i) b.push_back(0x91);  // arrays in arrays
  b.push_back(0x00);
  LolaSensors out;
  CHECK(parse_sensors(b.data(), b.size(), out).error ==
        sketchbot::hal::nao::msgpack::Error::too_deep);
}

TEST(LolaParserHostileInput, GarbageNeverCrashesOrReadsOutside) {
  // Deterministic garbage, and valid packets with single bytes flipped: each parse either
  // fails or succeeds, within the buffer (ASan/UBSan builds check the "within").
  std::uint64_t x = 0x2545F4914F6CDD1Dull;
  auto next = [&] {
    x ^= x << 13;
    x ^= x >> 7;
    x ^= x << 17;
    return x;
  };
  std::vector<std::uint8_t> g(kLolaSensorPacketSize);
  LolaSensors out;
  for (int round = 0; round < 2000; ++round) {
    for (auto& c : g) c = static_cast<std::uint8_t>(next());
    (void)parse_sensors(g.data(), g.size(), out);
  }
  const auto good = pack(known_sensors());
  for (std::size_t i = 0; i < good.size(); ++i) {
    auto b = good;
    b[i] ^= static_cast<std::uint8_t>(1u << (i % 8));
    const ParseError e = parse_sensors(b.data(), b.size(), out);
    CHECK(e.offset <= b.size());
  }
}

TEST_GROUP(LolaActuatorStream){};

TEST(LolaActuatorStream, SplitAtEveryByteWaitsForTheRest) {
  std::uint8_t b[1024];
  const std::size_t n = pack_actuators(known_actuators(), b, sizeof b);
  for (std::size_t cut = 0; cut < n; ++cut) {
    LolaActuators out{};
    std::size_t used = 1;
    const ParseError e = parse_actuators(b, cut, out, used);
    CHECK(e.error == sketchbot::hal::nao::msgpack::Error::truncated);
    LONGS_EQUAL(0, used);
    LONGS_EQUAL(0, out.present);  // nothing taken from a map still arriving
  }
  LolaActuators out{};
  std::size_t used = 0;
  CHECK_FALSE(parse_actuators(b, n, out, used));
  LONGS_EQUAL(n, used);
  CHECK(out.position == known_actuators().position);
}

TEST(LolaActuatorStream, ConcatenatedPartialMapsMergeAndTheLastValueWins) {
  std::uint8_t b[1024];
  sketchbot::hal::nao::msgpack::Writer w(b, sizeof b);
  float q1[25], q2[25], s[25];
  for (int i = 0; i < 25; ++i) {
    q1[i] = 0.1f;
    q2[i] = 0.2f;
    s[i] = 0.5f;
  }
  w.map(1);
  w.float_array("Position", q1, 25);
  w.map(2);
  w.float_array("Stiffness", s, 25);
  w.float_array("Position", q2, 25);
  LolaActuators out{};
  std::size_t off = 0, used = 0;
  int maps = 0;
  while (off < w.size()) {
    CHECK_FALSE(parse_actuators(b + off, w.size() - off, out, used));
    off += used;
    ++maps;
  }
  LONGS_EQUAL(2, maps);
  DOUBLES_EQUAL(0.2f, out.position[7], 0);
  DOUBLES_EQUAL(0.5f, out.stiffness[7], 0);
  CHECK(out.has(ActuatorKey::position) && out.has(ActuatorKey::stiffness));
  CHECK_FALSE(out.has(ActuatorKey::chest));
}
