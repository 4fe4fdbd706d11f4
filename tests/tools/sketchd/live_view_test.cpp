// The live view's server: every client gets the same state, while the log writer's thread
// feeds it (run under TSan too); the JSON the page reads.
#include <CppUTest/TestHarness.h>

#include <arpa/inet.h>
#include <httplib.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <atomic>
#include <string>
#include <thread>

#include "sketchd/live_view.hpp"

using namespace sketchbot;
using namespace sketchbot::tools;

namespace {
motion::Plan two_strokes() {
  motion::Plan p;
  p.region_m = std::array<double, 4>{0.0, 0.12, 0.0, 0.08};
  motion::Stroke a, b;
  a.points_m = {{0.01, 0.01}, {0.05, 0.01}};
  b.points_m = {{0.02, 0.03}, {0.06, 0.05}};
  p.strokes = {a, b};
  return p;
}
motion::LogRecord row(double t, double x, bool down, int stroke) {
  motion::LogRecord r;
  r.t_s = t;
  r.phase = motion::Phase::draw;
  r.stroke = stroke;
  r.pen_down = down ? 1 : 0;
  r.p_meas_m = {x, 0.01, 0.0};
  return r;
}
}  // namespace

TEST_GROUP(LiveView){};

TEST(LiveView, ThePathIsKeptEveryThreeTenthsOfAMillimetreAndAtEachPenChange) {
  auto v = LiveView::start(0, two_strokes(), 10.0);
  CHECK_TEXT(v.ok(), v.ok() ? "" : v.error().c_str());
  LiveView& view = **v;
  view.observe(row(0.00, 0.0100, false, 0));
  view.observe(row(0.01, 0.0101, true, 0));  // pen change: kept
  view.observe(row(0.02, 0.0102, true, 0));  // 0.1 mm: not kept
  view.observe(row(0.03, 0.0105, true, 0));  // 0.4 mm from the last kept: kept
  STRCMP_EQUAL(
      "{\"t_s\": 0.03, \"total_s\": 10.00, \"left_s\": 9.97, \"pen\": \"\", \"phase\": "
      "\"draw\", \"stroke\": 0, \"strokes\": 2, "
      "\"link\": \"ok\", \"state\": \"drawing\", \"ended\": false, \"truncated\": false, "
      "\"n\": 3, \"path\": "
      "[[0.01000, 0.01000, 0], [0.01010, 0.01000, 1], [0.01050, 0.01000, 1]]}",
      view.state_json(0).c_str());
  // Only what is new since the client's last count.
  STRCMP_CONTAINS("\"n\": 3, \"path\": [[0.01050, 0.01000, 1]]", view.state_json(2).c_str());
  STRCMP_CONTAINS("\"path\": []", view.state_json(9).c_str());
  STRCMP_EQUAL(
      "{\"region\": [0.00000, 0.12000, 0.00000, 0.08000], \"strokes\": [[[0.01000, 0.01000], "
      "[0.05000, 0.01000]], [[0.02000, 0.03000], [0.06000, 0.05000]]]}",
      view.plan_json().c_str());
  view.finish("stopped: tracking error (elbow)");
  STRCMP_CONTAINS("\"state\": \"stopped: tracking error (elbow)\", \"ended\": true",
                  view.state_json(0).c_str());
}

TEST(LiveView, ThePathIsBoundedAndSaysSo) {
  auto v = LiveView::start(0, two_strokes(), 10.0);
  CHECK_TEXT(v.ok(), v.ok() ? "" : v.error().c_str());
  LiveView& view = **v;
  for (std::size_t k = 0; k < kMaxPathPoints + 100; ++k)
    view.observe(
        row(static_cast<double>(k) * 0.01, 0.01 + static_cast<double>(k) * 0.001, true, 0));
  const std::string s = view.state_json(kMaxPathPoints - 1);
  STRCMP_CONTAINS("\"truncated\": true", s.c_str());
  STRCMP_CONTAINS(("\"n\": " + std::to_string(kMaxPathPoints) + ",").c_str(), s.c_str());
}

TEST(LiveView, EveryClientGetsTheSameStateWhileTheWriterFeedsIt) {
  auto v = LiveView::start(0, two_strokes(), 10.0);
  CHECK(v.ok());
  LiveView& view = **v;
  CHECK(view.port() > 0);
  std::atomic<bool> done{false};
  std::thread writer([&] {  // the log writer's thread
    for (int k = 0; k < 2000; ++k) view.observe(row(k * 0.01, 0.01 + k * 1e-5, true, 0));
    done = true;
  });
  httplib::Client a("127.0.0.1", view.port()), b("127.0.0.1", view.port());
  int polls = 0;
  while (!done || polls < 3) {
    auto ra = a.Get("/state.json?since=0");
    CHECK(ra && ra->status == 200);
    ++polls;
  }
  writer.join();
  // Once fed, two clients read the same bytes.
  auto ra = a.Get("/state.json?since=0");
  auto rb = b.Get("/state.json?since=0");
  CHECK(ra && rb);
  STRCMP_EQUAL(ra->body.c_str(), rb->body.c_str());
  STRCMP_EQUAL(view.state_json(0).c_str(), ra->body.c_str());
  auto page = a.Get("/");
  CHECK(page && page->status == 200);
  STRCMP_CONTAINS("<svg id=\"paper\"", page->body.c_str());
  CHECK(a.Get("/plan.json")->body == view.plan_json());
  // The port is taken now: a second view on it is refused with the reason.
  auto again = LiveView::start(view.port(), two_strokes(), 1.0);
  CHECK(!again.ok());
  STRCMP_CONTAINS("cannot listen on 127.0.0.1:", again.error().c_str());
}

TEST(LiveView, APortThatAnEarlierRunLeftInTimeWaitIsFree) {
  // A run's page served a client and closed first: its port is in TIME_WAIT for a minute.
  // Before, the next run's `--view PORT` was refused ("Address already in use").
  const int listener = ::socket(AF_INET, SOCK_STREAM, 0);
  const int yes = 1;
  (void)::setsockopt(listener, SOL_SOCKET, SO_REUSEADDR, &yes, sizeof yes);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  CHECK(::bind(listener, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0);
  CHECK(::listen(listener, 1) == 0);
  socklen_t len = sizeof addr;
  CHECK(::getsockname(listener, reinterpret_cast<sockaddr*>(&addr), &len) == 0);
  const int client = ::socket(AF_INET, SOCK_STREAM, 0);
  CHECK(::connect(client, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) == 0);
  const int served = ::accept(listener, nullptr, nullptr);
  CHECK(served >= 0);
  ::close(served);  // the server's side closes first: its port goes to TIME_WAIT
  char b = 0;
  (void)::read(client, &b, 1);
  ::close(client);
  ::close(listener);
  const int port = ntohs(addr.sin_port);
  auto v = LiveView::start(port, two_strokes(), 10.0);
  CHECK_TEXT(v.ok(), v.ok() ? "" : v.error().c_str());
  if (v.ok()) LONGS_EQUAL(port, (*v)->port());
}

TEST(LiveView, TheTimeLeftStandsStillInAPauseAndAtAPenChangeWhichNamesThePenWanted) {
  motion::Plan plan = two_strokes();
  plan.pens = {{"outline", "#000000"}, {"red", "#ff0000"}};
  plan.strokes[1].pen = 1;
  auto v = LiveView::start(0, plan, 10.0);
  CHECK_TEXT(v.ok(), v.ok() ? "" : v.error().c_str());
  LiveView& view = **v;
  // 3 s drawn, 2 s paused, 1 s drawn, then 4 s parked for the pen change.
  double t = 0;
  auto run = [&](motion::Phase ph, int stroke, double seconds) {
    for (const double end = t + seconds; t < end - 1e-9; t += 0.01) {
      motion::LogRecord r = row(t, 0.01, ph == motion::Phase::draw, stroke);
      r.phase = ph;
      view.observe(r);
    }
  };
  run(motion::Phase::draw, 0, 3.0);
  run(motion::Phase::pause, 0, 2.0);
  run(motion::Phase::draw, 0, 1.0);
  STRCMP_CONTAINS("\"left_s\": 6.01, \"pen\": \"pen 1 (outline, #000000)\"",
                  view.state_json(0).c_str());
  run(motion::Phase::change, 0, 4.0);
  STRCMP_CONTAINS("\"left_s\": 6.01, \"pen\": \"pen 2 (red, #ff0000)\", \"phase\": \"change\"",
                  view.state_json(0).c_str());
  run(motion::Phase::draw, 1, 1.0);
  STRCMP_CONTAINS("\"left_s\": 5.01, \"pen\": \"pen 2 (red, #ff0000)\"",
                  view.state_json(0).c_str());
}
