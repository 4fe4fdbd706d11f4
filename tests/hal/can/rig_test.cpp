// The CAN rig (hal/can/rig.hpp): a peer on the in-process bus answers within the host's send,
// on the loop's clock; the host's traffic is recorded as candump lines; the in-process bus
// without a peer, and an interface that does not exist, are refused by name. The rig on a
// real vcan0 runs in the HIL tests (the loopback and CiA 402 arms on vcan0).
#include <CppUTest/TestHarness.h>

#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "sketchbot/hal/can/candump.hpp"
#include "sketchbot/hal/can/rig.hpp"
#include "support/process.hpp"

using namespace sketchbot;
using namespace sketchbot::hal;
using namespace sketchbot::hal::can;

namespace {

// Answers a frame on 0x100 with the same data on 0x180; counts its polls and its power-on.
struct Echo final : SimulatedPeer {
  Transport* out = nullptr;
  int frames = 0, polls = 0, powered = 0;
  const Clock* clock = nullptr;
  std::vector<std::int64_t> seen_at;
  std::vector<Filter> listen_filters() const override { return {exact_standard_id(0x100)}; }
  void connect(Transport& t) noexcept override { out = &t; }
  void poll() noexcept override { ++polls; }
  void power_on() noexcept override { ++powered; }
  void on_frame(const RxFrame& f) noexcept override {
    ++frames;
    seen_at.push_back(f.stamp_ns);
    Frame reply = f.frame;
    reply.can_id = 0x180;
    out->send(reply);
  }
};

std::vector<std::string> lines_of(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> v;
  for (std::string l; std::getline(in, l);) v.push_back(l);
  return v;
}

}  // namespace

TEST_GROUP(CanRig) {
  VirtualClock clock{7'000'000'000};
};

TEST(CanRig, APeerOnTheInProcessBusAnswersWithinTheSendOnTheLoopsClock) {
  Rig rig({"test", "inprocess", ""}, clock);
  CHECK(rig.inprocess());
  POINTERS_EQUAL(&clock, &rig.peer_clock());
  Echo echo;
  const Result<> r = rig.open({exact_standard_id(0x180)}, &echo);
  CHECK_TEXT(r.ok(), r ? "" : r.error().c_str());
  LONGS_EQUAL(1, echo.powered);
  CHECK(rig.host().send(make_frame(0x100, {1, 2, 3})) == TxStatus::ok);
  LONGS_EQUAL(1, echo.frames);
  CHECK_EQUAL(7'000'000'000, echo.seen_at[0]);
  RxFrame rx;
  CHECK(rig.host().receive(rx, 0) == RxStatus::frame);
  STRCMP_EQUAL("180#010203", to_text(rx.frame).c_str());
  // A frame the peer does not listen to reaches nobody.
  CHECK(rig.host().send(make_frame(0x101, {9})) == TxStatus::ok);
  LONGS_EQUAL(1, echo.frames);
  CHECK(rig.host().receive(rx, 0) == RxStatus::timeout);
  // While the backend waits for an answer, idle() runs the peer's timers.
  const auto idle = rig.idle();
  CHECK(static_cast<bool>(idle));
  idle();
  idle();
  LONGS_EQUAL(2, echo.polls);
}

TEST(CanRig, TheHostsTrafficIsRecordedAsCandumpLinesSentAndReceived) {
  const std::string path = test::temp_dir("can-rig") + "/traffic.log";
  {
    Rig rig({"test", "inprocess", path}, clock);
    Echo echo;
    CHECK(rig.open({exact_standard_id(0x180)}, &echo).ok());
    CHECK(rig.host().send(make_frame(0x100, {0xAB})) == TxStatus::ok);
    RxFrame rx;
    clock.advance_ns(1'500'000);
    CHECK(rig.host().receive(rx, 0) == RxStatus::frame);
    rig.close();
    rig.close();  // twice is harmless
  }
  const std::vector<std::string> lines = lines_of(path);
  LONGS_EQUAL(2, lines.size());
  STRCMP_EQUAL("(0000000007.000000) inprocess 100#AB T", lines[0].c_str());
  STRCMP_EQUAL("(0000000007.001500) inprocess 180#AB R", lines[1].c_str());
  for (const std::string& l : lines) {
    CandumpEntry e;
    CHECK_TEXT(parse_candump_line(l, e).ok(), l.c_str());
  }
}

TEST(CanRig, TheInProcessBusWithoutAPeerIsRefusedByTheBackendsName) {
  Rig rig({"cia402", "inprocess", ""}, clock);
  const Result<> r = rig.open({}, nullptr);
  CHECK_FALSE(r.ok());
  STRCMP_EQUAL("cia402: the in-process bus has no devices on it but simulated ones",
               r.error().c_str());
}

TEST(CanRig, OnAnInterfaceThePeerRunsOnTheMonotonicClockAndAMissingOneIsNamed) {
  Rig rig({"test", "nocan7", ""}, clock);
  CHECK_FALSE(rig.inprocess());
  CHECK_FALSE(rig.peer_clock().is_virtual());
  CHECK_FALSE(static_cast<bool>(rig.idle()));
  Echo echo;
  const Result<> r = rig.open({exact_standard_id(0x180)}, &echo);
  CHECK_FALSE(r.ok());
  CHECK_TEXT(r.error().find("nocan7") != std::string::npos, r.error().c_str());
  LONGS_EQUAL(0, echo.powered);  // nothing powers on before the bus is there
}
