// Frame lengths on the wire against an independent bit-string implementation (Python,
// written separately from the C++), and the documented bounds.
#include <CppUTest/TestHarness.h>

#include <random>

#include "sketchbot/hal/can/bus_load.hpp"
#include "sketchbot/hal/mit/mit_codec.hpp"

using namespace sketchbot::hal::can;
using namespace sketchbot::hal::mit;

TEST_GROUP(BusLoad){};

TEST(BusLoad, ExactLengthsMatchTheReference) {
  LONGS_EQUAL(126, frame_bits(make_frame(0x001, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF})));
  LONGS_EQUAL(53, frame_bits(make_frame(0x000, {})));
  LONGS_EQUAL(126, frame_bits(make_frame(0x7FF, {0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF, 0xFF})));
  LONGS_EQUAL(127, frame_bits(make_frame(0x000, {0, 0, 0, 0, 0, 0, 0, 0})));
  LONGS_EQUAL(81, frame_bits(make_frame(0x123, {0xDE, 0xAD, 0xBE, 0xEF})));
  Frame ext = make_frame(0, {0x00, 0x11, 0x22, 0x33, 0x44, 0x55, 0x66, 0x77});
  ext.can_id = 0x12345678 | CAN_EFF_FLAG;
  LONGS_EQUAL(134, frame_bits(ext));
}

TEST(BusLoad, EveryFrameLiesWithinTheDocumentedBounds) {
  std::mt19937 rng(3);
  for (int i = 0; i < 20000; ++i) {
    Frame f{};
    const bool ext = (rng() & 1) != 0;
    f.can_id = ext ? ((rng() & CAN_EFF_MASK) | CAN_EFF_FLAG) : (rng() & CAN_SFF_MASK);
    f.len = static_cast<std::uint8_t>(rng() % 9);
    for (int b = 0; b < f.len; ++b) f.data[b] = static_cast<std::uint8_t>(rng());
    const int n = f.len;
    const int bits = frame_bits(f);
    if (ext) {
      CHECK(bits >= 67 + 8 * n && bits <= 80 + 10 * n);
    } else {
      CHECK(bits >= 47 + 8 * n && bits <= 55 + 10 * n);
    }
  }
}

TEST(BusLoad, MeterReportsPercentOfTheCycleCapacity) {
  BusLoadMeter m(1e6, 0.01);  // 10,000 bits per 10 ms cycle
  const Frame f = make_frame(0x001, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF});
  for (int i = 0; i < 3; ++i) m.add(f);
  m.end_cycle();
  LONGS_EQUAL(378, m.last_bits());
  DOUBLES_EQUAL(3.78, m.last_percent(), 1e-12);
  m.end_cycle();
  LONGS_EQUAL(0, m.last_bits());
  LONGS_EQUAL(378, m.max_bits());
  DOUBLES_EQUAL(1.89, m.mean_percent(), 1e-12);
}
