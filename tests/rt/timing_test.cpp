// Timing histograms: percentiles from 1 µs bins, min/avg/max, overflow.
#include <CppUTest/TestHarness.h>

#include "sketchbot/rt/timing.hpp"

using namespace sketchbot::rt;

TEST_GROUP(Timing){};

TEST(Timing, PercentilesComeFromTheBins) {
  Histogram h(1000);
  for (int us = 0; us < 100; ++us) h.add(us * 1000 + 500);  // 0.5, 1.5, ..., 99.5 µs
  LONGS_EQUAL(100, h.count());
  DOUBLES_EQUAL(50, h.percentile_us(0.5), 0);
  DOUBLES_EQUAL(99, h.percentile_us(0.99), 0);
  DOUBLES_EQUAL(500, static_cast<double>(h.min_ns()), 0);
  DOUBLES_EQUAL(99500, static_cast<double>(h.max_ns()), 0);
  DOUBLES_EQUAL(50.0, h.avg_ns() / 1000.0, 1e-9);
}

TEST(Timing, LargeValuesOverflowButKeepTheirMax) {
  Histogram h(10);
  h.add(5'000);
  h.add(50'000'000);
  LONGS_EQUAL(1, h.overflow());
  DOUBLES_EQUAL(50000.0, h.percentile_us(1.0), 0);
}

TEST(Timing, SummaryAndJsonCarryTheFigures) {
  LoopTiming t;
  t.cycles = 3;
  t.overruns = 1;
  t.wake_latency.add(12'000);
  t.compute.add(7'000);
  STRCMP_CONTAINS("3 cycles of 10.000 ms (real clock), 1 overruns", t.summary().c_str());
  STRCMP_CONTAINS("\"p99_us\": 13", t.json().c_str());
}
