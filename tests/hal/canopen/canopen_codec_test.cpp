// The CANopen frames byte for byte, each against a worked example written out here from the
// frame layouts of CiA 301 (NMT, SYNC, heartbeat, EMCY, SDO) and CiA 402 (the statusword and
// controlword). CiA's texts are not available on this machine; the layouts used are the ones
// the open implementations document (python-canopen, CANopenNode; docs/can.md lists them), and
// each example says which service of CiA 301 it is.
#include <CppUTest/TestHarness.h>

#include <cstdint>
#include <string>

#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/canopen/cia402.hpp"

using namespace sketchbot::hal;
using namespace sketchbot::hal::canopen;

namespace {
std::string text(const can::Frame& f) {
  return can::to_text(f);
}
can::Frame frame(std::uint32_t id, std::initializer_list<std::uint8_t> bytes) {
  return can::make_frame(id, bytes);
}
}  // namespace

TEST_GROUP(CanopenFrames){};

TEST(CanopenFrames, PredefinedConnectionSetIds) {
  // CiA 301, the predefined connection set: function code (4 bits) + node id (7 bits).
  LONGS_EQUAL(0x083, emcy_id(3));
  LONGS_EQUAL(0x181, tpdo_id(1, 1));
  LONGS_EQUAL(0x282, tpdo_id(2, 2));
  LONGS_EQUAL(0x4FF, tpdo_id(4, 127));
  LONGS_EQUAL(0x203, rpdo_id(1, 3));
  LONGS_EQUAL(0x501, rpdo_id(4, 1));
  LONGS_EQUAL(0x585, sdo_response_id(5));
  LONGS_EQUAL(0x605, sdo_request_id(5));
  LONGS_EQUAL(0x77F, heartbeat_id(127));
}

TEST(CanopenFrames, NmtCommands) {
  // CiA 301 NMT module control: id 0, [command specifier, node id]; node 0 = every node.
  STRCMP_EQUAL("000#0100", text(nmt_frame(NmtCommand::start, 0)).c_str());
  STRCMP_EQUAL("000#0203", text(nmt_frame(NmtCommand::stop, 3)).c_str());
  STRCMP_EQUAL("000#8002", text(nmt_frame(NmtCommand::enter_pre_operational, 2)).c_str());
  STRCMP_EQUAL("000#8101", text(nmt_frame(NmtCommand::reset_node, 1)).c_str());
  STRCMP_EQUAL("000#827F", text(nmt_frame(NmtCommand::reset_communication, 127)).c_str());
}

TEST(CanopenFrames, SyncAndHeartbeat) {
  // SYNC without counter: id 0x080, no data. Heartbeat: 0x700 + node, one byte of NMT state.
  const can::Frame s = sync_frame();
  STRCMP_EQUAL("080#", text(s).c_str());
  LONGS_EQUAL(0, s.len);
  STRCMP_EQUAL("705#00", text(heartbeat_frame(5, NmtState::boot_up)).c_str());
  STRCMP_EQUAL("77F#05", text(heartbeat_frame(127, NmtState::operational)).c_str());
  STRCMP_EQUAL("701#7F", text(heartbeat_frame(1, NmtState::pre_operational)).c_str());
  Heartbeat hb;
  CHECK(decode_heartbeat(frame(0x703, {0x04}), hb));
  LONGS_EQUAL(3, hb.node);
  CHECK(hb.state == NmtState::stopped);
  CHECK(decode_heartbeat(frame(0x703, {0x85}), hb));  // bit 7: node guarding's toggle
  CHECK(hb.state == NmtState::operational);
  CHECK_FALSE(decode_heartbeat(frame(0x703, {0x06}), hb));  // no such state
  CHECK_FALSE(decode_heartbeat(frame(0x703, {0x05, 0x00}), hb));
  CHECK_FALSE(decode_heartbeat(frame(0x700, {0x05}), hb));  // node 0 does not exist
}

TEST(CanopenFrames, Emergency) {
  // CiA 301 EMCY write: code (u16 LE), error register (0x1001), 5 manufacturer bytes.
  Emcy e;
  CHECK(decode_emcy(frame(0x083, {0x11, 0x86, 0x81, 0, 0, 0, 0, 0}), e));
  LONGS_EQUAL(3, e.node);
  LONGS_EQUAL(0x8611, e.code);
  LONGS_EQUAL(0x81, e.error_register);
  STRCMP_EQUAL("following error (0x8611)", emcy_text(e.code).c_str());
  STRCMP_EQUAL("083#1186810000000000", text(emcy_frame(e)).c_str());
  STRCMP_EQUAL("life guard or heartbeat error (0x8130)", emcy_text(0x8130).c_str());
  STRCMP_EQUAL("temperature error, code 0x4281", emcy_text(0x4281).c_str());
  STRCMP_EQUAL("device-specific error, code 0xFF12", emcy_text(0xFF12).c_str());
  CHECK_FALSE(decode_emcy(frame(0x083, {0x11, 0x86}), e));              // EMCY is always 8 bytes
  CHECK_FALSE(decode_emcy(frame(0x080, {0, 0, 0, 0, 0, 0, 0, 0}), e));  // that id is SYNC
}

TEST(CanopenFrames, SdoExpeditedDownload) {
  // Initiate download, expedited, size indicated: ccs 1, n = 4 - length, e = 1, s = 1.
  // 0x6060:00 (INT8) = 8 on node 1: 0x2F; 0x1017:00 (UNSIGNED16) = 1000 on node 2: 0x2B;
  // 0x1016:01 (UNSIGNED32) = 0x007F0032 on node 3: 0x23. The server answers 0x60.
  const std::uint8_t mode[] = {8};
  STRCMP_EQUAL("601#2F60600008000000", text(sdo_download_expedited(1, {0x6060, 0}, mode)).c_str());
  const std::uint8_t ms[] = {0xE8, 0x03};
  STRCMP_EQUAL("602#2B171000E8030000", text(sdo_download_expedited(2, {0x1017, 0}, ms)).c_str());
  const std::uint8_t hb[] = {0x32, 0x00, 0x7F, 0x00};
  STRCMP_EQUAL(
      "603#23161001"
      "32007F00",
      text(sdo_download_expedited(3, {0x1016, 1}, hb)).c_str());
  STRCMP_EQUAL("583#6016100100000000", text(sdo_download_initiate_ack(3, {0x1016, 1})).c_str());
  const SdoMessage m = decode_sdo_request(frame(0x602, {0x2B, 0x17, 0x10, 0x00, 0xE8, 0x03, 0, 0}));
  CHECK(m.kind == SdoKind::download_initiate);
  CHECK(m.expedited);
  LONGS_EQUAL(2, m.length);
  LONGS_EQUAL(0x1017, m.object.index);
  LONGS_EQUAL(1000, get_le(m.data, 2));
  CHECK(decode_sdo_response(frame(0x583, {0x60, 0x16, 0x10, 0x01, 0, 0, 0, 0})).kind ==
        SdoKind::download_initiate_ack);
}

TEST(CanopenFrames, SdoUploads) {
  // Initiate upload 0x1000:00 (device type) of node 1: 0x40. An expedited answer of 4 bytes:
  // 0x43 and the value, here 0x00020192 (CiA 402, servo drive).
  STRCMP_EQUAL("601#4000100000000000", text(sdo_upload_initiate(1, {0x1000, 0})).c_str());
  const std::uint8_t dt[] = {0x92, 0x01, 0x02, 0x00};
  STRCMP_EQUAL("581#4300100092010200", text(sdo_upload_expedited(1, {0x1000, 0}, dt)).c_str());
  SdoMessage m =
      decode_sdo_response(frame(0x581, {0x43, 0x00, 0x10, 0x00, 0x92, 0x01, 0x02, 0x00}));
  CHECK(m.kind == SdoKind::upload_initiate_response);
  CHECK(m.expedited);
  LONGS_EQUAL(4, m.length);
  LONGS_EQUAL(0x00020192, get_le(m.data, 4));
  // A 2-byte answer: 0x4B.
  m = decode_sdo_response(frame(0x581, {0x4B, 0x41, 0x60, 0x00, 0x37, 0x02, 0, 0}));
  LONGS_EQUAL(2, m.length);
  LONGS_EQUAL(0x0237, get_le(m.data, 2));
  // Segmented: the answer 0x41 announces the size (here 0x1008:00, 11 bytes "sketchbot-1");
  // segment requests 0x60/0x70 alternate the toggle; the server's segments carry 7 bytes with
  // n = 7 - length in bits 3..1 and c = 1 on the last.
  STRCMP_EQUAL("581#410810000B000000",
               text(sdo_upload_initiate_segmented(1, {0x1008, 0}, 11)).c_str());
  STRCMP_EQUAL("601#6000000000000000", text(sdo_upload_segment_request(1, false)).c_str());
  STRCMP_EQUAL("601#7000000000000000", text(sdo_upload_segment_request(1, true)).c_str());
  const std::string name = "sketchbot-1";
  const auto* p = reinterpret_cast<const std::uint8_t*>(name.data());
  STRCMP_EQUAL("581#00736B6574636862",
               text(sdo_upload_segment(1, false, std::span(p, 7), false)).c_str());
  STRCMP_EQUAL("581#176F742D31000000",  // toggle 1, n = 3 (4 bytes), last: 0x10 | 0x06 | 0x01
               text(sdo_upload_segment(1, true, std::span(p + 7, 4), true)).c_str());
  m = decode_sdo_response(frame(0x581, {0x17, 'o', 't', '-', '1', 0, 0, 0}));
  CHECK(m.kind == SdoKind::upload_segment);
  CHECK(m.toggle);
  CHECK(m.last);
  LONGS_EQUAL(4, m.length);
}

TEST(CanopenFrames, SdoSegmentedDownload) {
  // Initiate 0x21 with the size; segments ccs 0; the server acknowledges each with 0x20/0x30.
  STRCMP_EQUAL("601#2100200109000000", text(sdo_download_initiate(1, {0x2000, 1}, 9)).c_str());
  const std::uint8_t d[] = {1, 2, 3, 4, 5, 6, 7, 8, 9};
  STRCMP_EQUAL("601#0001020304050607",
               text(sdo_download_segment(1, false, std::span(d, 7), false)).c_str());
  STRCMP_EQUAL("601#1B08090000000000",
               text(sdo_download_segment(1, true, std::span(d + 7, 2), true)).c_str());
  STRCMP_EQUAL("581#2000000000000000", text(sdo_download_segment_ack(1, false)).c_str());
  STRCMP_EQUAL("581#3000000000000000", text(sdo_download_segment_ack(1, true)).c_str());
  const SdoMessage m = decode_sdo_request(frame(0x601, {0x1B, 8, 9, 0, 0, 0, 0, 0}));
  CHECK(m.kind == SdoKind::download_segment);
  CHECK(m.toggle);
  CHECK(m.last);
  LONGS_EQUAL(2, m.length);
  CHECK(decode_sdo_response(frame(0x581, {0x30, 0, 0, 0, 0, 0, 0, 0})).kind ==
        SdoKind::download_segment_ack);
}

TEST(CanopenFrames, SdoAbortsAndTheirTexts) {
  // Abort transfer: 0x80, the object, the abort code (u32 LE).
  STRCMP_EQUAL("581#8000100000000206",
               text(sdo_abort(1, {0x1000, 0}, abort_code::no_object, true)).c_str());
  STRCMP_EQUAL("602#8060600030000906",
               text(sdo_abort(2, {0x6060, 0}, abort_code::bad_value, false)).c_str());
  const SdoMessage m =
      decode_sdo_response(frame(0x581, {0x80, 0x00, 0x16, 0x00, 0x43, 0x00, 0x04, 0x06}));
  CHECK(m.kind == SdoKind::abort);
  LONGS_EQUAL(0x1600, m.object.index);
  LONGS_EQUAL(0x06040043, m.abort_code);
  STRCMP_EQUAL("general parameter incompatibility (0x06040043)", abort_text(m.abort_code).c_str());
  STRCMP_EQUAL("object does not exist in the object dictionary (0x06020000)",
               abort_text(0x06020000).c_str());
  STRCMP_EQUAL("abort code 0x12345678 (not in CiA 301; see the drive's manual)",
               abort_text(0x12345678).c_str());
}

TEST(CanopenFrames, SdoDecodersRefuseWhatIsNotSdo) {
  CHECK(decode_sdo_request(frame(0x601, {0x40, 0, 0x10})).kind == SdoKind::invalid);  // short
  CHECK(decode_sdo_request(frame(0x601, {0xE0, 0, 0, 0, 0, 0, 0, 0})).kind == SdoKind::invalid);
  CHECK(decode_sdo_request(frame(0x601, {0xC0, 0, 0, 0, 0, 0, 0, 0})).kind ==
        SdoKind::unsupported);  // block download
  can::Frame rtr = frame(0x601, {});
  rtr.can_id |= CAN_RTR_FLAG;
  rtr.len = 8;
  CHECK(decode_sdo_request(rtr).kind == SdoKind::invalid);
}

TEST(CanopenFrames, PdoMappingEntries) {
  // Mapping entry: index << 16 | sub << 8 | bits: controlword 0x60400010, target 0x607A0020.
  LONGS_EQUAL(0x60400010u, pdo_map_entry(0x6040, 0, 16));
  LONGS_EQUAL(0x607A0020u, pdo_map_entry(0x607A, 0, 32));
  LONGS_EQUAL(0x60770010u, pdo_map_entry(0x6077, 0, 16));
  LONGS_EQUAL(0x80000181u, kPdoInvalid | tpdo_id(1, 1));
}

TEST_GROUP(Cia402States){};

TEST(Cia402States, StatuswordsDecodeToEveryState) {
  // CiA 402 statusword, masks 0x4F / 0x6F (remote, target reached and warning bits ignored).
  CHECK(decode_statusword(0x0000) == DriveState::not_ready_to_switch_on);
  CHECK(decode_statusword(0x0250) == DriveState::switch_on_disabled);
  CHECK(decode_statusword(0x0231) == DriveState::ready_to_switch_on);
  CHECK(decode_statusword(0x0233) == DriveState::switched_on);
  CHECK(decode_statusword(0x1637) == DriveState::operation_enabled);
  CHECK(decode_statusword(0x0217) == DriveState::quick_stop_active);
  CHECK(decode_statusword(0x021F) == DriveState::fault_reaction_active);
  CHECK(decode_statusword(0x0218) == DriveState::fault);
  CHECK(decode_statusword(0x0208) == DriveState::fault);
  for (DriveState s :
       {DriveState::not_ready_to_switch_on, DriveState::switch_on_disabled,
        DriveState::ready_to_switch_on, DriveState::switched_on, DriveState::operation_enabled,
        DriveState::quick_stop_active, DriveState::fault_reaction_active, DriveState::fault}) {
    CHECK_TEXT(decode_statusword(statusword_of(s)) == s, to_string(s));
  }
}

TEST(Cia402States, TheWayToOperationEnabled) {
  const auto up = DriveGoal::operation_enabled;
  LONGS_EQUAL(0x06, next_controlword(DriveState::switch_on_disabled, up, 0));
  LONGS_EQUAL(0x07, next_controlword(DriveState::ready_to_switch_on, up, 0x06));
  LONGS_EQUAL(0x0F, next_controlword(DriveState::switched_on, up, 0x07));
  LONGS_EQUAL(0x0F, next_controlword(DriveState::operation_enabled, up, 0x0F));
  LONGS_EQUAL(0x00, next_controlword(DriveState::quick_stop_active, up, 0x0F));
  LONGS_EQUAL(0x00, next_controlword(DriveState::not_ready_to_switch_on, up, 0));
  // Fault reset is a rising edge of bit 7: 0x80 after a 0, a 0 after a 0x80.
  LONGS_EQUAL(0x80, next_controlword(DriveState::fault, up, 0x00));
  LONGS_EQUAL(0x00, next_controlword(DriveState::fault, up, 0x80));
  CHECK(reached(DriveState::operation_enabled, up));
  CHECK_FALSE(reached(DriveState::switched_on, up));
}

TEST(Cia402States, TheWayToSwitchOnDisabled) {
  const auto down = DriveGoal::switch_on_disabled;
  LONGS_EQUAL(0x07, next_controlword(DriveState::operation_enabled, down, 0x0F));  // disable op
  LONGS_EQUAL(0x06, next_controlword(DriveState::switched_on, down, 0x07));
  LONGS_EQUAL(0x00, next_controlword(DriveState::ready_to_switch_on, down, 0x06));
  LONGS_EQUAL(0x00, next_controlword(DriveState::quick_stop_active, down, 0x0F));
  LONGS_EQUAL(0x80, next_controlword(DriveState::fault, down, 0x07));
  CHECK(reached(DriveState::switch_on_disabled, down));
}
