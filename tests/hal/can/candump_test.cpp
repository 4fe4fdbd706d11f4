// candump log lines: can-utils' own layout, python-can's unpadded variant, every malformed case.
#include <CppUTest/TestHarness.h>

#include <cstring>
#include <string>

#include "sketchbot/hal/can/candump.hpp"

using namespace sketchbot::hal::can;

namespace {
CandumpEntry parse_ok(const char* line) {
  CandumpEntry e;
  const CandumpParse p = parse_candump_line(line, e);
  if (!p.ok()) FAIL((std::string(line) + ": " + to_string(p.error)).c_str());
  return e;
}
void check_error(const char* line, CandumpError expected, std::size_t column) {
  CandumpEntry e;
  const CandumpParse p = parse_candump_line(line, e);
  STRCMP_EQUAL(to_string(expected), to_string(p.error));
  LONGS_EQUAL(column, p.column);
}
std::string format(const CandumpEntry& e) {
  char buf[128];
  const std::size_t n = format_candump_line(e, buf, sizeof buf);
  return std::string(buf, n);
}
}  // namespace

TEST_GROUP(Candump){};

TEST(Candump, ReadsCanUtilsLines) {
  const CandumpEntry e = parse_ok("(1700000000.000100) vcan0 001#7FFF7FF0000007FF\n");
  CHECK_EQUAL(1700000000000100000LL, e.time_ns);
  STRCMP_EQUAL("vcan0", e.iface);
  STRCMP_EQUAL("001#7FFF7FF0000007FF", to_text(e.frame).c_str());
  LONGS_EQUAL(0, e.direction);
}

TEST(Candump, ReadsPythonCanLines) {
  // python-can: unpadded seconds, %f fraction, always a direction; lowercase hex is accepted.
  const CandumpEntry e = parse_ok("(0.0) vcan0 001#8d00100100820100 R");
  CHECK_EQUAL(0, e.time_ns);
  STRCMP_EQUAL("001#8D00100100820100", to_text(e.frame).c_str());
  LONGS_EQUAL('R', e.direction);
  const CandumpEntry t = parse_ok("(12.5) can1 7FF#00 T\r\n");
  CHECK_EQUAL(12500000000LL, t.time_ns);
  LONGS_EQUAL('T', t.direction);
}

TEST(Candump, ReadsExtendedRemoteErrorAndRawDlcFrames) {
  CandumpEntry e = parse_ok("(0000000001.000000) can0 12345678#0011223344556677");
  CHECK(is_extended(e.frame));
  CHECK_EQUAL(0x12345678u, frame_id(e.frame));
  e = parse_ok("(1.000000) can0 123#R");
  CHECK(is_remote(e.frame));
  LONGS_EQUAL(0, e.frame.len);
  e = parse_ok("(1.000000) can0 123#R5");
  LONGS_EQUAL(5, e.frame.len);
  e = parse_ok("(1.000000) can0 20000040#0000000000000000");
  CHECK(is_error(e.frame));
  CHECK(decode_error_frame(e.frame).bus_off);
  e = parse_ok("(1.000000) can0 123#DE.AD.BE.EF");
  STRCMP_EQUAL("123#DEADBEEF", to_text(e.frame).c_str());
  e = parse_ok("(1.000000) can0 123#1122334455667788_C");
  LONGS_EQUAL(12, e.raw_dlc);
  e = parse_ok("(1.123456789) can0 001#");  // nanosecond stamps (candump -N), no data
  CHECK_EQUAL(1123456789LL, e.time_ns);
  LONGS_EQUAL(0, e.frame.len);
}

TEST(Candump, NamesTheProblemAndItsColumn) {
  check_error("vcan0 001#00", CandumpError::no_timestamp, 1);
  check_error("(12) vcan0 001#00", CandumpError::bad_timestamp, 4);
  check_error("(1.x) vcan0 001#00", CandumpError::bad_timestamp, 4);
  // 12 digits of seconds ×1e9 would overflow int64: refused at the digit that crosses.
  check_error("(999999999999.000000) vcan0 001#00", CandumpError::timestamp_range, 11);
  check_error("(9223372036.000000) vcan0 001#00", CandumpError::timestamp_range, 11);
  CHECK(parse_ok("(9223372035.999999) vcan0 001#00").time_ns == 9223372035'999999000);
  check_error("(1.0)", CandumpError::no_interface, 6);
  check_error("(1.0) averyveryverylongname0 001#00", CandumpError::interface_too_long, 7);
  check_error("(1.0) vcan0", CandumpError::no_frame, 12);
  // From a fuzz run (tests/fuzz/regressions/fuzz_candump/): a NUL and control bytes in the
  // interface name were taken as a name; Linux names are printable ASCII.
  check_error(
      "(1.0) v\x0c"
      "ca 001#00",
      CandumpError::bad_interface, 8);
  {
    // The whole line, NUL included (a C string would end at it): the NUL is refused too.
    static constexpr char kLine[] = "(1.0) v\0ca 001#00";
    CandumpEntry e;
    const CandumpParse p = parse_candump_line(std::string_view(kLine, sizeof kLine - 1), e);
    STRCMP_EQUAL(to_string(CandumpError::bad_interface), to_string(p.error));
    LONGS_EQUAL(8, p.column);
  }
  check_error("(1.0) vcan0 01#00", CandumpError::bad_id, 13);
  check_error("(1.0) vcan0 800#00", CandumpError::bad_id, 13);
  check_error("(1.0) vcan0 001#0", CandumpError::bad_data, 17);
  check_error("(1.0) vcan0 001#0G", CandumpError::bad_data, 17);
  check_error("(1.0) vcan0 001#001122334455667788", CandumpError::bad_data, 33);
  check_error("(1.0) vcan0 001#R9", CandumpError::bad_rtr, 18);
  check_error("(1.0) vcan0 001#0011_C", CandumpError::bad_raw_dlc, 21);
  check_error("(1.0) vcan0 001##1DEAD", CandumpError::can_fd, 17);
  check_error("(1.0) vcan0 001#00 X", CandumpError::bad_suffix, 20);
}

TEST(Candump, WritesCandumpsOwnLayoutAndReadsItBack) {
  CandumpEntry e;
  e.time_ns = 1700000000000100000LL;
  std::strcpy(e.iface, "vcan0");
  e.frame = make_frame(1, {0x7F, 0xFF, 0x7F, 0xF0, 0x00, 0x00, 0x07, 0xFF});
  STRCMP_EQUAL("(1700000000.000100) vcan0 001#7FFF7FF0000007FF", format(e).c_str());
  e.time_ns = 10'000'000;
  e.direction = 'T';
  STRCMP_EQUAL("(0000000000.010000) vcan0 001#7FFF7FF0000007FF T", format(e).c_str());
  e.frame.can_id = 0x1ABCDEF0 | CAN_EFF_FLAG;
  e.frame.len = 0;
  e.direction = 0;
  STRCMP_EQUAL("(0000000000.010000) vcan0 1ABCDEF0#", format(e).c_str());
  CandumpEntry back;
  CHECK(parse_candump_line(format(e), back).ok());
  CHECK_EQUAL(e.frame.can_id, back.frame.can_id);
  char tiny[8];
  LONGS_EQUAL(0, format_candump_line(e, tiny, sizeof tiny));
}
