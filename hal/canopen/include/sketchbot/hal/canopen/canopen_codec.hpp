// CANopen (CiA 301) frames as a master uses them: NMT, SYNC, heartbeat, EMCY and SDO, with the
// predefined connection set's COB-IDs. Bit-exact builders and decoders, and the texts of SDO
// abort codes and EMCY error codes. What we rely on and where it comes from: docs/can.md.
//
// COB-IDs for node n (1..127): EMCY 0x080+n, TPDO1..4 0x180/0x280/0x380/0x480+n, RPDO1..4
// 0x200/0x300/0x400/0x500+n, SDO server→client 0x580+n, client→server 0x600+n, heartbeat
// 0x700+n; NMT 0x000 and SYNC 0x080 are not node ids.
// SDO, 8 bytes: byte 0 command specifier, bytes 1-2 index (little-endian), byte 3 sub-index,
// bytes 4-7 data; a segment carries up to 7 bytes in bytes 1-7. All multi-byte values are
// little-endian, as CANopen sends them.
//
// Every function here is real-time safe (no allocation, bounded time) except the to_text ones.
#pragma once

#include <cstddef>
#include <cstdint>
#include <span>
#include <string>

#include "sketchbot/hal/can/frame.hpp"

namespace sketchbot::hal::canopen {

using can::Frame;

constexpr std::uint32_t kNmtId = 0x000;
constexpr std::uint32_t kSyncId = 0x080;
constexpr std::uint8_t kMaxNode = 127;

constexpr std::uint32_t emcy_id(std::uint8_t node) noexcept {
  return 0x080u + node;
}
/// TPDO k (1..4) of a node: what the drive sends.
constexpr std::uint32_t tpdo_id(int k, std::uint8_t node) noexcept {
  return 0x180u + 0x100u * static_cast<std::uint32_t>(k - 1) + node;
}
/// RPDO k (1..4) of a node: what the drive receives.
constexpr std::uint32_t rpdo_id(int k, std::uint8_t node) noexcept {
  return 0x200u + 0x100u * static_cast<std::uint32_t>(k - 1) + node;
}
constexpr std::uint32_t sdo_response_id(std::uint8_t node) noexcept {
  return 0x580u + node;
}
constexpr std::uint32_t sdo_request_id(std::uint8_t node) noexcept {
  return 0x600u + node;
}
constexpr std::uint32_t heartbeat_id(std::uint8_t node) noexcept {
  return 0x700u + node;
}

// ---- NMT, SYNC, heartbeat -------------------------------------------------------------------

enum class NmtCommand : std::uint8_t {
  start = 0x01,
  stop = 0x02,
  enter_pre_operational = 0x80,
  reset_node = 0x81,
  reset_communication = 0x82,
};
/// The state a heartbeat reports (its byte 0, bit 7 being the node-guarding toggle).
enum class NmtState : std::uint8_t {
  boot_up = 0x00,
  stopped = 0x04,
  operational = 0x05,
  pre_operational = 0x7F,
};
const char* to_string(NmtCommand c) noexcept;
const char* to_string(NmtState s) noexcept;

/// NMT command to one node (1..127), or to all with node 0.
Frame nmt_frame(NmtCommand c, std::uint8_t node) noexcept;
/// SYNC without a counter (DLC 0).
Frame sync_frame() noexcept;
Frame heartbeat_frame(std::uint8_t node, NmtState s) noexcept;

struct Heartbeat {
  std::uint8_t node = 0;
  NmtState state = NmtState::boot_up;
};
/// True for a well-formed heartbeat (id 0x701..0x77F, 1 byte, a known state).
bool decode_heartbeat(const Frame& f, Heartbeat& out) noexcept;

// ---- EMCY -----------------------------------------------------------------------------------

struct Emcy {
  std::uint8_t node = 0;
  std::uint16_t code = 0;           ///< 0x0000: error reset / no error
  std::uint8_t error_register = 0;  ///< object 0x1001
  std::uint8_t vendor[5] = {};
};
/// True for an EMCY frame (id 0x081..0x0FF, 8 bytes).
bool decode_emcy(const Frame& f, Emcy& out) noexcept;
Frame emcy_frame(const Emcy& e) noexcept;
/// "Following error" for the codes CiA 301/402 name; otherwise the class ("temperature error,
/// device-specific code 0x4281"). Never empty.
std::string emcy_text(std::uint16_t code);

// ---- SDO ------------------------------------------------------------------------------------

/// The object an SDO addresses.
struct ObjectAddress {
  std::uint16_t index = 0;
  std::uint8_t sub = 0;
};

/// What an SDO frame is. Client requests and server responses share command specifiers, so the
/// decoder is told which direction the frame went.
enum class SdoKind : std::uint8_t {
  // client → server
  download_initiate,  ///< expedited (data inside) or segmented (size inside)
  download_segment,
  upload_initiate,
  upload_segment_request,
  // server → client
  download_initiate_ack,
  download_segment_ack,
  upload_initiate_response,  ///< expedited (data inside) or segmented (size inside)
  upload_segment,
  // both
  abort,
  unsupported,  ///< a valid specifier we do not speak (block transfer)
  invalid,      ///< not an SDO: wrong length or specifier
};

struct SdoMessage {
  SdoKind kind = SdoKind::invalid;
  ObjectAddress object;         ///< initiate, ack of initiate, abort
  bool expedited = false;       ///< initiate: the data is in the frame
  bool size_indicated = false;  ///< initiate: size (segmented) or data length (expedited) given
  std::uint32_t size = 0;       ///< segmented initiate: total bytes
  std::uint8_t data[7] = {};    ///< expedited: bytes 4..; segment: bytes 1..
  std::uint8_t length = 0;      ///< bytes valid in data
  bool toggle = false;          ///< segments and their acks
  bool last = false;            ///< segment: no more to follow
  std::uint32_t abort_code = 0;
};

SdoMessage decode_sdo_request(const Frame& f) noexcept;
SdoMessage decode_sdo_response(const Frame& f) noexcept;

// Client requests (to 0x600+node).
/// Expedited download of 1..4 bytes, size indicated.
Frame sdo_download_expedited(std::uint8_t node, ObjectAddress o,
                             std::span<const std::uint8_t> data) noexcept;
/// Initiates a segmented download of `size` bytes.
Frame sdo_download_initiate(std::uint8_t node, ObjectAddress o, std::uint32_t size) noexcept;
/// One segment of 0..7 bytes.
Frame sdo_download_segment(std::uint8_t node, bool toggle, std::span<const std::uint8_t> data,
                           bool last) noexcept;
Frame sdo_upload_initiate(std::uint8_t node, ObjectAddress o) noexcept;
Frame sdo_upload_segment_request(std::uint8_t node, bool toggle) noexcept;
/// Abort from the client (to 0x600+node) or, with from_server, from the server (0x580+node).
Frame sdo_abort(std::uint8_t node, ObjectAddress o, std::uint32_t code, bool from_server) noexcept;

// Server responses (to 0x580+node).
Frame sdo_download_initiate_ack(std::uint8_t node, ObjectAddress o) noexcept;
Frame sdo_download_segment_ack(std::uint8_t node, bool toggle) noexcept;
/// Expedited upload response with 1..4 bytes.
Frame sdo_upload_expedited(std::uint8_t node, ObjectAddress o,
                           std::span<const std::uint8_t> data) noexcept;
/// Segmented upload response announcing `size` bytes.
Frame sdo_upload_initiate_segmented(std::uint8_t node, ObjectAddress o,
                                    std::uint32_t size) noexcept;
Frame sdo_upload_segment(std::uint8_t node, bool toggle, std::span<const std::uint8_t> data,
                         bool last) noexcept;

/// SDO abort codes of CiA 301 that we send or meet.
namespace abort_code {
constexpr std::uint32_t toggle_bit = 0x05030000;
constexpr std::uint32_t timeout = 0x05040000;
constexpr std::uint32_t bad_command = 0x05040001;
constexpr std::uint32_t out_of_memory = 0x05040005;
constexpr std::uint32_t unsupported_access = 0x06010000;
constexpr std::uint32_t write_only = 0x06010001;
constexpr std::uint32_t read_only = 0x06010002;
constexpr std::uint32_t no_object = 0x06020000;
constexpr std::uint32_t not_mappable = 0x06040041;
constexpr std::uint32_t pdo_too_long = 0x06040042;
constexpr std::uint32_t incompatible = 0x06040043;
constexpr std::uint32_t length_mismatch = 0x06070010;
constexpr std::uint32_t no_sub = 0x06090011;
constexpr std::uint32_t bad_value = 0x06090030;
constexpr std::uint32_t value_too_high = 0x06090031;
constexpr std::uint32_t value_too_low = 0x06090032;
constexpr std::uint32_t general = 0x08000000;
constexpr std::uint32_t device_state = 0x08000022;
}  // namespace abort_code
/// "Object does not exist in the object dictionary (0x06020000)". Never empty.
std::string abort_text(std::uint32_t code);

// ---- PDO mapping ----------------------------------------------------------------------------

/// A mapping entry (objects 0x1600.. / 0x1A00..): index << 16 | sub << 8 | length in bits.
constexpr std::uint32_t pdo_map_entry(std::uint16_t index, std::uint8_t sub,
                                      std::uint8_t bits) noexcept {
  return static_cast<std::uint32_t>(index) << 16 | static_cast<std::uint32_t>(sub) << 8 | bits;
}
/// Bit 31 of a PDO's COB-ID entry (sub 1 of 0x1400../0x1800..): the PDO does not exist.
constexpr std::uint32_t kPdoInvalid = 0x80000000u;

// ---- little-endian helpers -------------------------------------------------------------------

constexpr std::uint32_t get_le(const std::uint8_t* p, std::size_t n) noexcept {
  std::uint32_t v = 0;
  for (std::size_t i = 0; i < n; ++i) v |= static_cast<std::uint32_t>(p[i]) << (8 * i);
  return v;
}
constexpr void put_le(std::uint8_t* p, std::uint32_t v, std::size_t n) noexcept {
  for (std::size_t i = 0; i < n; ++i) p[i] = static_cast<std::uint8_t>(v >> (8 * i));
}

}  // namespace sketchbot::hal::canopen
