// The log format: the header and rows the writer makes are read back exactly, byte for byte
// against a hand-written row, and bad rows are named by line and column.
#include <CppUTest/TestHarness.h>

#include <cstring>
#include <string>
#include <vector>

#include "sketchbot/motion/log_format.hpp"

using namespace sketchbot;
using namespace sketchbot::motion;

namespace {

LogRecord sample() {
  LogRecord r;
  r.t_s = 1.23;
  r.stroke = 4;
  r.pen_down = 1;
  r.phase = Phase::draw;
  r.status = LinkStatus::degraded;
  r.q_ref = {0.1, -0.2};
  r.q = {0.11, -0.21};
  r.effort = {1.5, -2.5};
  r.p_ref_m = {0.01, 0.02, 0.0};
  r.p_meas_m = {0.0101, 0.0199, 0.0001};
  r.cycle = 912;
  return r;
}

const std::vector<std::string> kJoints = {"A", "B"};

std::string row_of(const LogRecord& r, std::size_t joints = 2) {
  char buf[kMaxLogRowChars];
  const std::size_t n = format_log_row(r, joints, buf, sizeof buf);
  return std::string(buf, n);
}

}  // namespace

TEST_GROUP(LogFormat){};

TEST(LogFormat, HeaderAndRowByteForByte) {
  STRCMP_EQUAL(
      "t_s,phase,stroke,pen_down,status,q_ref_A,q_ref_B,q_A,q_B,effort_A,effort_B,"
      "ref_x_m,ref_y_m,ref_z_m,meas_x_m,meas_y_m,meas_z_m,cycle,hot_joint,hot_status,hot_c,"
      "button\n",
      log_header(kJoints).c_str());
  STRCMP_EQUAL(
      "1.2300,draw,4,1,degraded,0.100000,-0.200000,0.110000,-0.210000,1.500000,-2.500000,"
      "0.010000,0.020000,0.000000,0.010100,0.019900,0.000100,912,-1,0,0.0,0\n",
      row_of(sample()).c_str());
  LogRecord hot = sample();
  hot.hot_joint = 1;
  hot.hot_status = 2;
  hot.hot_c = 61.25;
  CHECK(row_of(hot).ends_with(",912,1,2,61.2,0\n") || row_of(hot).ends_with(",912,1,2,61.3,0\n"));
  LogRecord pressed = sample();
  pressed.button = 2;  // a long press of the robot's button
  CHECK(row_of(pressed).ends_with(",0.0,2\n"));
}

TEST(LogFormat, RoundTrip) {
  config::Diagnostics d("log.csv");
  LogLayout l;
  std::string head = log_header(kJoints);
  head.pop_back();
  CHECK(parse_log_header(head, l, d));
  LONGS_EQUAL(2, l.joints.size());
  STRCMP_EQUAL("B", l.joints[1].c_str());
  for (Phase p : {Phase::approach, Phase::draw, Phase::ret, Phase::stop_lift, Phase::stop_hold,
                  Phase::rest, Phase::finished, Phase::pause, Phase::probe}) {
    LogRecord in = sample();
    in.phase = p;
    std::string row = row_of(in);
    row.pop_back();
    LogRecord out;
    CHECK_TEXT(parse_log_row(l, row, 2, out, d), d.format_all().c_str());
    CHECK(out.phase == p);
    CHECK(out.status == LinkStatus::degraded);
    LONGS_EQUAL(4, out.stroke);
    DOUBLES_EQUAL(1.23, out.t_s, 1e-12);
    DOUBLES_EQUAL(-0.21, out.q[1], 1e-12);
    DOUBLES_EQUAL(-2.5, out.effort[1], 1e-12);
    DOUBLES_EQUAL(0.0199, out.p_meas_m[1], 1e-12);
    LONGS_EQUAL(912, out.cycle);
  }
}

TEST(LogFormat, RowsThatDoNotFitAreRefusedNotTruncated) {
  char small[20];
  LONGS_EQUAL(0, format_log_row(sample(), 2, small, sizeof small));
  char buf[kMaxLogRowChars];
  LONGS_EQUAL(0, format_log_row(sample(), kMaxJoints + 1, buf, sizeof buf));
  // The longest row fits the documented bound.
  LogRecord big = sample();
  big.t_s = 1e9;
  big.stroke = -2147483647;
  for (auto* a : {&big.q_ref, &big.q, &big.effort}) a->fill(-1e12);
  big.p_ref_m = {-1e12, -1e12, -1e12};
  big.p_meas_m = big.p_ref_m;
  big.cycle = UINT64_MAX;
  CHECK(format_log_row(big, kMaxJoints, buf, sizeof buf) > 0);
}

TEST(LogFormat, BadHeadersAndRowsNameLineAndColumn) {
  {
    config::Diagnostics d("log.csv");
    LogLayout l;
    CHECK(!parse_log_header("t_s,phase,stroke", l, d));
    STRCMP_EQUAL("log.csv:1:1: not a sketchd log: no column 'pen_down'",
                 d.format(d.errors()[0]).c_str());
  }
  config::Diagnostics ok("log.csv");
  LogLayout l;
  std::string head = log_header(kJoints);
  head.pop_back();
  CHECK(parse_log_header(head, l, ok));
  std::string good = row_of(sample());
  good.pop_back();
  auto error_of = [&](const std::string& row) {
    config::Diagnostics d("log.csv");
    LogRecord r;
    CHECK(!parse_log_row(l, row, 7, r, d));
    return d.format(d.errors()[0]);
  };
  STRCMP_EQUAL("log.csv:7:1: expected 22 fields, found 3", error_of("1,draw,2").c_str());
  {
    std::string b = good;
    b.back() = '7';
    STRCMP_CONTAINS("button: '7' is not 0, 1 or 2", error_of(b).c_str());
  }
  std::string bad = good;
  bad.replace(0, 6, "nan");
  STRCMP_EQUAL("log.csv:7:1: t_s: 'nan' is not a finite number", error_of(bad).c_str());
  bad = good;
  bad.replace(bad.find("draw"), 4, "dance");
  STRCMP_EQUAL("log.csv:7:8: phase: 'dance' is not a phase", error_of(bad).c_str());
  bad = good;
  bad.replace(bad.find("degraded"), 8, "meh");
  STRCMP_CONTAINS("status: 'meh' is not ok, degraded or fault", error_of(bad).c_str());
  bad = good;
  bad.replace(bad.rfind(",912"), 4, ",9.5");
  STRCMP_CONTAINS("cycle: '9.5' is not a cycle number", error_of(bad).c_str());
  bad = good;
  bad.replace(bad.find(",4,"), 3, ",4.5,");
  STRCMP_CONTAINS("stroke: '4.5' is not a stroke index", error_of(bad).c_str());
  bad = good;
  bad.replace(bad.find("1.500000"), 8, "x");
  STRCMP_CONTAINS("effort_A: 'x' is not a finite number", error_of(bad).c_str());
}
