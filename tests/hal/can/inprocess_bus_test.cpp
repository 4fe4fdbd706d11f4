// The in-process bus behaves like CAN_RAW sockets on one interface.
#include <CppUTest/TestHarness.h>

#include <vector>

#include "sketchbot/hal/can/inprocess_bus.hpp"

using namespace sketchbot::hal;
using namespace sketchbot::hal::can;

namespace {
struct Echo final : FrameListener {
  InProcessEndpoint* out = nullptr;
  int seen = 0;
  void on_frame(const RxFrame& f) noexcept override {
    ++seen;
    Frame reply = f.frame;
    reply.can_id = 0x000;
    out->send(reply);
  }
};
}  // namespace

TEST_GROUP(InProcessBus) {
  VirtualClock clock{5'000};
};

TEST(InProcessBus, DeliversToOthersNotToTheSender) {
  InProcessBus bus(clock);
  InProcessEndpoint& a = bus.attach({});
  InProcessEndpoint& b = bus.attach({});
  CHECK(a.send(make_frame(0x10, {1, 2})) == TxStatus::ok);
  RxFrame rx;
  CHECK(a.receive(rx, 0) == RxStatus::timeout);
  CHECK(b.receive(rx, 1'000'000) == RxStatus::frame);
  STRCMP_EQUAL("010#0102", to_text(rx.frame).c_str());
  CHECK_EQUAL(5'000, rx.stamp_ns);
  CHECK(b.receive(rx, 0) == RxStatus::timeout);
}

TEST(InProcessBus, FiltersAndErrorFramesWorkLikeCanRaw) {
  InProcessBus bus(clock);
  const Filter only_0x20[] = {exact_standard_id(0x20)};
  InProcessEndpoint& tx = bus.attach({});
  InProcessEndpoint& rx20 = bus.attach(only_0x20);
  InProcessEndpoint& errs = bus.attach(only_0x20, true);
  tx.send(make_frame(0x21, {}));
  tx.send(make_frame(0x20, {7}));
  Frame busoff{};
  busoff.can_id = CAN_ERR_FLAG | CAN_ERR_BUSOFF;
  busoff.len = 8;
  tx.send(busoff);
  RxFrame f;
  CHECK(rx20.receive(f, 0) == RxStatus::frame);
  STRCMP_EQUAL("020#07", to_text(f.frame).c_str());
  CHECK(rx20.receive(f, 0) == RxStatus::timeout);  // neither 0x21 nor the error frame
  CHECK(errs.receive(f, 0) == RxStatus::frame);
  CHECK(errs.receive(f, 0) == RxStatus::frame);
  CHECK(decode_error_frame(f.frame).bus_off);
  LONGS_EQUAL(1, errs.stats().error_frames);
}

TEST(InProcessBus, ListenersAnswerWithinTheSend) {
  InProcessBus bus(clock);
  Echo echo;
  const Filter cmd[] = {exact_standard_id(0x01)};
  const Filter reply[] = {exact_standard_id(0x00)};
  InProcessEndpoint& host = bus.attach(reply);
  echo.out = &bus.attach(cmd, false, &echo);
  host.send(make_frame(0x01, {0xAB}));
  LONGS_EQUAL(1, echo.seen);
  RxFrame f;
  CHECK(host.receive(f, 0) == RxStatus::frame);
  STRCMP_EQUAL("000#AB", to_text(f.frame).c_str());
}

TEST(InProcessBus, AFullQueueDropsAndCounts) {
  InProcessBus bus(clock);
  InProcessEndpoint& tx = bus.attach({});
  InProcessEndpoint& rx = bus.attach({});
  for (std::size_t i = 0; i < InProcessEndpoint::kQueueCapacity + 10; ++i) {
    tx.send(make_frame(0x1, {static_cast<std::uint8_t>(i)}));
  }
  LONGS_EQUAL(InProcessEndpoint::kQueueCapacity, rx.pending());
  CHECK_EQUAL(10u, rx.stats().kernel_drops);
  RxFrame f;
  CHECK(rx.receive(f, 0) == RxStatus::frame);
  LONGS_EQUAL(0, f.frame.data[0]);  // oldest first
}

TEST(InProcessBus, OversizedFramesAreRefused) {
  InProcessBus bus(clock);
  InProcessEndpoint& tx = bus.attach({});
  Frame f = make_frame(1, {});
  f.len = 9;
  CHECK(tx.send(f) == TxStatus::error);
}

TEST(InProcessBus, ListenersAnsweringEachOtherForeverAreCutAndCounted) {
  InProcessBus bus(clock);
  Echo a, b;
  const Filter to_a[] = {exact_standard_id(0x000)};
  const Filter to_b[] = {exact_standard_id(0x000)};
  a.out = &bus.attach(to_a, false, &a);
  b.out = &bus.attach(to_b, false, &b);
  InProcessEndpoint& host = bus.attach({});
  host.send(make_frame(0x000, {1}));  // a and b echo on 0x000: each answers the other
  CHECK(bus.wire_overflows() > 0);
  CHECK(a.seen > 10 && b.seen > 10);
}
