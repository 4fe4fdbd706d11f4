// The robot's button as the hard loop reads it: debounced, a press on release, a long press
// once while held, nothing for a bounce.
#include <CppUTest/TestHarness.h>

#include <vector>

#include "sketchbot/rt/button.hpp"

using sketchbot::rt::RobotButton;
using Event = RobotButton::Event;

namespace {

// The events of a raw input given as (down, cycles) runs at 10 ms, with the cycle each came.
std::vector<std::pair<Event, int>> events(std::initializer_list<std::pair<bool, int>> runs) {
  RobotButton b;
  std::vector<std::pair<Event, int>> out;
  int k = 0;
  for (const auto& [down, n] : runs) {
    for (int i = 0; i < n; ++i, ++k) {
      const Event e = b.update(down, 0.01);
      if (e != Event::none) out.emplace_back(e, k);
    }
  }
  return out;
}

}  // namespace

TEST_GROUP(RobotButton){};

TEST(RobotButton, APressIsSaidWhenItComesUp) {
  const auto e = events({{false, 10}, {true, 30}, {false, 10}});
  LONGS_EQUAL(1, e.size());
  CHECK(e[0].first == Event::press);
  LONGS_EQUAL(10 + 30 + 2, e[0].second);  // up for 3 cycles (30 ms) counts
}

TEST(RobotButton, ABounceShorterThanTheDebounceIsNothing) {
  // 20 ms down, twice, and a 20 ms drop-out in a held press: one press, on the real release.
  const auto e = events({{true, 2},
                         {false, 5},
                         {true, 2},
                         {false, 5},
                         {true, 50},
                         {false, 2},
                         {true, 50},
                         {false, 10}});
  LONGS_EQUAL(1, e.size());
  CHECK(e[0].first == Event::press);
}

TEST(RobotButton, HeldTwoSecondsIsALongPressOnceAndItsReleaseSaysNothing) {
  const auto e = events({{true, 350}, {false, 20}, {true, 10}, {false, 10}});
  LONGS_EQUAL(2, e.size());
  CHECK(e[0].first == Event::long_press);
  // 30 ms to count as down, then 2 s held.
  LONGS_EQUAL(2 + 200 - 1, e[0].second);
  CHECK(e[1].first == Event::press);  // a short press after it is a press again
  LONGS_EQUAL(350 + 20 + 10 + 2, e[1].second);
}
