#include "sketchbot/hal/canopen/canopen_codec.hpp"

#include <cstdio>

namespace sketchbot::hal::canopen {
namespace {

Frame frame_of(std::uint32_t id, std::uint8_t len) noexcept {
  Frame f{};
  f.can_id = id & CAN_SFF_MASK;
  f.len = len;
  return f;
}

Frame sdo_frame(std::uint32_t id, std::uint8_t command, ObjectAddress o) noexcept {
  Frame f = frame_of(id, 8);
  f.data[0] = command;
  put_le(&f.data[1], o.index, 2);
  f.data[3] = o.sub;
  return f;
}

// A code and its text, for the tables of CiA 301 / 402 below.
struct Known {
  std::uint32_t code;
  const char* text;
};

// "text (0x....)" for a code in `table`, or null.
template <std::size_t N>
const char* find_text(const Known (&table)[N], std::uint32_t code) {
  for (const Known& k : table) {
    if (k.code == code) return k.text;
  }
  return nullptr;
}

bool plain_data_frame(const Frame& f) noexcept {
  return !can::is_error(f) && !can::is_extended(f) && !can::is_remote(f);
}

// Fills the initiate fields of an (up/down)load initiate frame: n, e, s in bits 3..0.
void read_initiate(const Frame& f, SdoMessage& m) noexcept {
  const std::uint8_t c = f.data[0];
  m.object = {static_cast<std::uint16_t>(get_le(&f.data[1], 2)), f.data[3]};
  m.expedited = (c & 0x02) != 0;
  m.size_indicated = (c & 0x01) != 0;
  if (m.expedited) {
    m.length = m.size_indicated ? static_cast<std::uint8_t>(4 - ((c >> 2) & 0x03)) : 4;
    for (std::uint8_t i = 0; i < m.length; ++i) m.data[i] = f.data[4 + i];
  } else if (m.size_indicated) {
    m.size = get_le(&f.data[4], 4);
  }
}

void read_segment(const Frame& f, SdoMessage& m) noexcept {
  const std::uint8_t c = f.data[0];
  m.toggle = (c & 0x10) != 0;
  m.last = (c & 0x01) != 0;
  m.length = static_cast<std::uint8_t>(7 - ((c >> 1) & 0x07));
  for (std::uint8_t i = 0; i < m.length; ++i) m.data[i] = f.data[1 + i];
}

void read_abort(const Frame& f, SdoMessage& m) noexcept {
  m.kind = SdoKind::abort;
  m.object = {static_cast<std::uint16_t>(get_le(&f.data[1], 2)), f.data[3]};
  m.abort_code = get_le(&f.data[4], 4);
}

Frame segment(std::uint32_t id, std::uint8_t base, bool toggle, std::span<const std::uint8_t> d,
              bool last) noexcept {
  const std::size_t n = d.size() > 7 ? 7 : d.size();
  Frame f = frame_of(id, 8);
  f.data[0] =
      static_cast<std::uint8_t>(base | (toggle ? 0x10 : 0) | ((7 - n) << 1) | (last ? 0x01 : 0));
  for (std::size_t i = 0; i < n; ++i) f.data[1 + i] = d[i];
  return f;
}

Frame expedited(std::uint32_t id, std::uint8_t base, ObjectAddress o,
                std::span<const std::uint8_t> d) noexcept {
  const std::size_t n = d.empty() ? 1 : (d.size() > 4 ? 4 : d.size());
  Frame f = sdo_frame(id, static_cast<std::uint8_t>(base | ((4 - n) << 2) | 0x03), o);
  for (std::size_t i = 0; i < n && i < d.size(); ++i) f.data[4 + i] = d[i];
  return f;
}

}  // namespace

const char* to_string(NmtCommand c) noexcept {
  switch (c) {
    case NmtCommand::start:
      return "start";
    case NmtCommand::stop:
      return "stop";
    case NmtCommand::enter_pre_operational:
      return "enter pre-operational";
    case NmtCommand::reset_node:
      return "reset node";
    case NmtCommand::reset_communication:
      return "reset communication";
  }
  return "?";
}

const char* to_string(NmtState s) noexcept {
  switch (s) {
    case NmtState::boot_up:
      return "boot-up";
    case NmtState::stopped:
      return "stopped";
    case NmtState::operational:
      return "operational";
    case NmtState::pre_operational:
      return "pre-operational";
  }
  return "?";
}

Frame nmt_frame(NmtCommand c, std::uint8_t node) noexcept {
  Frame f = frame_of(kNmtId, 2);
  f.data[0] = static_cast<std::uint8_t>(c);
  f.data[1] = node;
  return f;
}

Frame sync_frame() noexcept {
  return frame_of(kSyncId, 0);
}

Frame heartbeat_frame(std::uint8_t node, NmtState s) noexcept {
  Frame f = frame_of(heartbeat_id(node), 1);
  f.data[0] = static_cast<std::uint8_t>(s);
  return f;
}

bool decode_heartbeat(const Frame& f, Heartbeat& out) noexcept {
  if (!plain_data_frame(f) || f.len != 1) return false;
  const std::uint32_t id = can::frame_id(f);
  if (id <= 0x700 || id > 0x77F) return false;
  const std::uint8_t s = f.data[0] & 0x7F;  // bit 7: the node-guarding toggle
  if (s != 0x00 && s != 0x04 && s != 0x05 && s != 0x7F) return false;
  out.node = static_cast<std::uint8_t>(id - 0x700);
  out.state = static_cast<NmtState>(s);
  return true;
}

bool decode_emcy(const Frame& f, Emcy& out) noexcept {
  if (!plain_data_frame(f) || f.len != 8) return false;
  const std::uint32_t id = can::frame_id(f);
  if (id <= 0x080 || id > 0x0FF) return false;
  out.node = static_cast<std::uint8_t>(id - 0x080);
  out.code = static_cast<std::uint16_t>(get_le(&f.data[0], 2));
  out.error_register = f.data[2];
  for (int i = 0; i < 5; ++i) out.vendor[i] = f.data[3 + i];
  return true;
}

Frame emcy_frame(const Emcy& e) noexcept {
  Frame f = frame_of(emcy_id(e.node), 8);
  put_le(&f.data[0], e.code, 2);
  f.data[2] = e.error_register;
  for (int i = 0; i < 5; ++i) f.data[3 + i] = e.vendor[i];
  return f;
}

std::string emcy_text(std::uint16_t code) {
  // The codes CiA 301 (table 21) and CiA 402 name that a drive is likely to send.
  static constexpr Known kKnown[] = {
      {0x0000, "error reset or no error"},
      {0x1000, "generic error"},
      {0x2310, "continuous over-current"},
      {0x2320, "short circuit at the outputs"},
      {0x3110, "mains over-voltage"},
      {0x3120, "mains under-voltage"},
      {0x3210, "DC-link over-voltage"},
      {0x3220, "DC-link under-voltage"},
      {0x4210, "excess temperature of the device"},
      {0x4310, "excess temperature of the drive"},
      {0x5530, "data storage (EEPROM) error"},
      {0x6100, "internal software error"},
      {0x7121, "motor blocked"},
      {0x7300, "sensor error"},
      {0x7305, "incremental sensor 1 fault"},
      {0x8110, "CAN overrun (objects lost)"},
      {0x8120, "CAN in error passive mode"},
      {0x8130, "life guard or heartbeat error"},
      {0x8140, "recovered from bus off"},
      {0x8150, "CAN-ID collision"},
      {0x8210, "PDO not processed due to length error"},
      {0x8220, "PDO length exceeded"},
      {0x8611, "following error"},
      {0x8612, "reference limit"},
      {0xFF00, "device-specific error"},
  };
  char hex[8];
  std::snprintf(hex, sizeof hex, "0x%04X", code);
  if (const char* t = find_text(kKnown, code)) return std::string(t) + " (" + hex + ")";
  const char* cls = "unknown error class";
  switch (code >> 12) {
    case 0x1:
      cls = "generic error";
      break;
    case 0x2:
      cls = "current error";
      break;
    case 0x3:
      cls = "voltage error";
      break;
    case 0x4:
      cls = "temperature error";
      break;
    case 0x5:
      cls = "device hardware error";
      break;
    case 0x6:
      cls = "device software error";
      break;
    case 0x7:
      cls = "additional modules error";
      break;
    case 0x8:
      cls = "monitoring error";
      break;
    case 0x9:
      cls = "external error";
      break;
    case 0xF:
      cls = (code >> 8) == 0xFF ? "device-specific error" : "additional functions error";
      break;
    default:
      break;
  }
  return std::string(cls) + ", code " + hex;
}

SdoMessage decode_sdo_request(const Frame& f) noexcept {
  SdoMessage m;
  if (!plain_data_frame(f) || f.len != 8) return m;
  switch (f.data[0] >> 5) {
    case 0:
      m.kind = SdoKind::download_segment;
      read_segment(f, m);
      break;
    case 1:
      m.kind = SdoKind::download_initiate;
      read_initiate(f, m);
      break;
    case 2:
      m.kind = SdoKind::upload_initiate;
      m.object = {static_cast<std::uint16_t>(get_le(&f.data[1], 2)), f.data[3]};
      break;
    case 3:
      m.kind = SdoKind::upload_segment_request;
      m.toggle = (f.data[0] & 0x10) != 0;
      break;
    case 4:
      read_abort(f, m);
      break;
    case 5:
    case 6:
      m.kind = SdoKind::unsupported;
      break;
    default:
      break;
  }
  return m;
}

SdoMessage decode_sdo_response(const Frame& f) noexcept {
  SdoMessage m;
  if (!plain_data_frame(f) || f.len != 8) return m;
  switch (f.data[0] >> 5) {
    case 0:
      m.kind = SdoKind::upload_segment;
      read_segment(f, m);
      break;
    case 1:
      m.kind = SdoKind::download_segment_ack;
      m.toggle = (f.data[0] & 0x10) != 0;
      break;
    case 2:
      m.kind = SdoKind::upload_initiate_response;
      read_initiate(f, m);
      break;
    case 3:
      m.kind = SdoKind::download_initiate_ack;
      m.object = {static_cast<std::uint16_t>(get_le(&f.data[1], 2)), f.data[3]};
      break;
    case 4:
      read_abort(f, m);
      break;
    case 5:
    case 6:
      m.kind = SdoKind::unsupported;
      break;
    default:
      break;
  }
  return m;
}

Frame sdo_download_expedited(std::uint8_t node, ObjectAddress o,
                             std::span<const std::uint8_t> data) noexcept {
  return expedited(sdo_request_id(node), 0x20, o, data);
}

Frame sdo_download_initiate(std::uint8_t node, ObjectAddress o, std::uint32_t size) noexcept {
  Frame f = sdo_frame(sdo_request_id(node), 0x21, o);
  put_le(&f.data[4], size, 4);
  return f;
}

Frame sdo_download_segment(std::uint8_t node, bool toggle, std::span<const std::uint8_t> data,
                           bool last) noexcept {
  return segment(sdo_request_id(node), 0x00, toggle, data, last);
}

Frame sdo_upload_initiate(std::uint8_t node, ObjectAddress o) noexcept {
  return sdo_frame(sdo_request_id(node), 0x40, o);
}

Frame sdo_upload_segment_request(std::uint8_t node, bool toggle) noexcept {
  Frame f = frame_of(sdo_request_id(node), 8);
  f.data[0] = static_cast<std::uint8_t>(0x60 | (toggle ? 0x10 : 0));
  return f;
}

Frame sdo_abort(std::uint8_t node, ObjectAddress o, std::uint32_t code, bool from_server) noexcept {
  Frame f = sdo_frame(from_server ? sdo_response_id(node) : sdo_request_id(node), 0x80, o);
  put_le(&f.data[4], code, 4);
  return f;
}

Frame sdo_download_initiate_ack(std::uint8_t node, ObjectAddress o) noexcept {
  return sdo_frame(sdo_response_id(node), 0x60, o);
}

Frame sdo_download_segment_ack(std::uint8_t node, bool toggle) noexcept {
  Frame f = frame_of(sdo_response_id(node), 8);
  f.data[0] = static_cast<std::uint8_t>(0x20 | (toggle ? 0x10 : 0));
  return f;
}

Frame sdo_upload_expedited(std::uint8_t node, ObjectAddress o,
                           std::span<const std::uint8_t> data) noexcept {
  return expedited(sdo_response_id(node), 0x40, o, data);
}

Frame sdo_upload_initiate_segmented(std::uint8_t node, ObjectAddress o,
                                    std::uint32_t size) noexcept {
  Frame f = sdo_frame(sdo_response_id(node), 0x41, o);
  put_le(&f.data[4], size, 4);
  return f;
}

Frame sdo_upload_segment(std::uint8_t node, bool toggle, std::span<const std::uint8_t> data,
                         bool last) noexcept {
  return segment(sdo_response_id(node), 0x00, toggle, data, last);
}

std::string abort_text(std::uint32_t code) {
  // CiA 301, table 22 (SDO abort codes).
  static constexpr Known kKnown[] = {
      {0x05030000, "toggle bit not alternated"},
      {0x05040000, "SDO protocol timed out"},
      {0x05040001, "client/server command specifier not valid or unknown"},
      {0x05040002, "invalid block size"},
      {0x05040003, "invalid sequence number"},
      {0x05040004, "CRC error"},
      {0x05040005, "out of memory"},
      {0x06010000, "unsupported access to an object"},
      {0x06010001, "attempt to read a write-only object"},
      {0x06010002, "attempt to write a read-only object"},
      {0x06020000, "object does not exist in the object dictionary"},
      {0x06040041, "object cannot be mapped to the PDO"},
      {0x06040042,
       "the number and length of the objects to be mapped would exceed the PDO "
       "length"},
      {0x06040043, "general parameter incompatibility"},
      {0x06040047, "general internal incompatibility in the device"},
      {0x06060000, "access failed due to a hardware error"},
      {0x06070010, "data type does not match, length of service parameter does not match"},
      {0x06070012, "data type does not match, length of service parameter too high"},
      {0x06070013, "data type does not match, length of service parameter too low"},
      {0x06090011, "sub-index does not exist"},
      {0x06090030, "invalid value for parameter"},
      {0x06090031, "value of parameter written too high"},
      {0x06090032, "value of parameter written too low"},
      {0x06090036, "maximum value is less than minimum value"},
      {0x060A0023, "resource not available: SDO connection"},
      {0x08000000, "general error"},
      {0x08000020, "data cannot be transferred or stored to the application"},
      {0x08000021,
       "data cannot be transferred or stored to the application because of local "
       "control"},
      {0x08000022,
       "data cannot be transferred or stored to the application because of the "
       "present device state"},
      {0x08000023,
       "object dictionary dynamic generation failed or no object dictionary is "
       "present"},
      {0x08000024, "no data available"},
  };
  char hex[16];
  std::snprintf(hex, sizeof hex, "0x%08X", code);
  if (const char* t = find_text(kKnown, code)) return std::string(t) + " (" + hex + ")";
  return std::string("abort code ") + hex + " (not in CiA 301; see the drive's manual)";
}

}  // namespace sketchbot::hal::canopen
