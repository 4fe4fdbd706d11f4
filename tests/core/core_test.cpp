// The vocabulary every layer uses: Result (value or message) and the SPSC ring.
#include <CppUTest/TestHarness.h>

#include <atomic>
#include <cmath>
#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/core/spsc_ring.hpp"
#include "sketchbot/core/window.hpp"

using namespace sketchbot;

namespace {
Result<int> half(int x) {
  if (x % 2 != 0) return fail(std::to_string(x) + " is odd");
  return x / 2;
}
Result<> check(bool good) {
  if (!good) return fail("not good");
  return ok();
}
}  // namespace

TEST_GROUP(Result){};

TEST(Result, HoldsAValueOrAMessage) {
  const Result<int> a = half(8);
  CHECK(a.ok());
  CHECK(static_cast<bool>(a));
  LONGS_EQUAL(4, *a);
  STRCMP_EQUAL("", a.error().c_str());
  const Result<int> b = half(7);
  CHECK(!b.ok());
  CHECK(!b);
  STRCMP_EQUAL("7 is odd", b.error().c_str());
}

TEST(Result, VoidAndContext) {
  CHECK(check(true).ok());
  const Result<> r = check(false);
  CHECK(!r);
  STRCMP_EQUAL("not good", r.error().c_str());
  const Result<> c = with_context("step: ", r);
  STRCMP_EQUAL("step: not good", c.error().c_str());
  const Result<int> v = Error{half(3).error()};
  STRCMP_EQUAL("3 is odd", v.error().c_str());
}

TEST(Result, MovesItsValueOut) {
  Result<std::unique_ptr<int>> r = std::make_unique<int>(5);
  std::unique_ptr<int> p = *std::move(r);
  LONGS_EQUAL(5, *p);
  Result<std::string> s = std::string("text");
  auto o = std::move(s).take();
  CHECK(o.has_value());
  STRCMP_EQUAL("text", o->c_str());
  Result<std::string> e = fail("no");
  CHECK(!std::move(e).take().has_value());
}

TEST_GROUP(SpscRing){};

TEST(SpscRing, RoundsUpRefusesWhenFullAndCounts) {
  core::SpscRing<int> ring(5);
  LONGS_EQUAL(8, ring.capacity());
  int pushed = 0;
  while (ring.push(pushed)) ++pushed;
  LONGS_EQUAL(8, pushed);
  LONGS_EQUAL(1, ring.dropped());
  int v = -1;
  for (int i = 0; i < pushed; ++i) {
    CHECK(ring.pop(v));
    LONGS_EQUAL(i, v);
  }
  CHECK(!ring.pop(v));
}

TEST(SpscRing, ATwoThreadStreamArrivesInOrder) {
  core::SpscRing<long> ring(64);
  constexpr long kCount = 50000;
  std::atomic<bool> done{false};
  long expect = 0;
  bool in_order = true;
  std::thread consumer([&] {
    long v = 0;
    for (;;) {
      const bool finished = done.load(std::memory_order_acquire);
      while (ring.pop(v)) {
        in_order = in_order && v == expect;
        ++expect;
      }
      if (finished) break;  // everything pushed before `done` has been popped
      std::this_thread::yield();
    }
  });
  for (long i = 0; i < kCount; ++i) {
    while (!ring.push(i)) std::this_thread::yield();
  }
  done.store(true, std::memory_order_release);
  consumer.join();
  CHECK(in_order);
  LONGS_EQUAL(kCount, expect);
}

TEST_GROUP(JsonWriter){};

TEST(JsonWriter, NestsAndPlacesEveryComma) {
  sketchbot::JsonWriter w;
  w.begin_object().field("a", 1).key("b").begin_array().value(2).value(true).null().end_array();
  w.key("c").begin_object().end_object().field("d", std::uint64_t{18446744073709551615u});
  w.end_object();
  STRCMP_EQUAL(R"({"a": 1, "b": [2, true, null], "c": {}, "d": 18446744073709551615})",
               w.str().c_str());
  CHECK(w.complete());
}

TEST(JsonWriter, EscapesQuotesBackslashesAndControlBytes) {
  sketchbot::JsonWriter w;
  w.value(std::string_view("a\"b\\c\n\x01", 7));
  STRCMP_EQUAL(R"("a\"b\\c\u000a\u0001")", w.str().c_str());
}

TEST(JsonWriter, NumbersKeepTheirFormatAndNonFiniteIsNull) {
  sketchbot::JsonWriter w;
  w.begin_array().value(0.1).fixed(2.0, 3).fixed(1.5, 0).value(std::nan("")).fixed(HUGE_VAL, 2);
  w.end_array();
  STRCMP_EQUAL("[0.1, 2.000, 2, null, null]", w.str().c_str());
}

TEST(JsonWriter, NewlineBreaksBeforeTheNextMemberOnly) {
  sketchbot::JsonWriter w;
  w.begin_object().field("a", 1).newline().field("b", 2).end_object();
  STRCMP_EQUAL("{\"a\": 1,\n \"b\": 2}", w.str().c_str());
  CHECK(!sketchbot::JsonWriter().begin_object().complete());
}

TEST_GROUP(Window){};

TEST(Window, FromCountAndForever) {
  constexpr sketchbot::Window never{};
  CHECK(!never.contains(0));
  constexpr sketchbot::Window two{3, 2};
  CHECK(!two.contains(2));
  CHECK(two.contains(3));
  CHECK(two.contains(4));
  CHECK(!two.contains(5));
  constexpr sketchbot::Window on{7, 0};
  CHECK(!on.contains(6));
  CHECK(on.contains(7));
  CHECK(on.contains(1'000'000'000));
}
