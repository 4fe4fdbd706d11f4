// Simulated CiA 402 servo drives answering on a CAN bus, one CANopen node each.
//
// Each drive has an object dictionary (the communication objects of CiA 301 and the drive
// objects of CiA 402 that a cyclic-synchronous host uses), NMT (boot-up, pre-operational,
// operational, stopped, both resets), an SDO server (expedited and segmented), PDOs mapped
// from its dictionary (checked as CiA 301 requires: a PDO is remapped only while invalid,
// with sub 0 = 0), a heartbeat producer (0x1017) and consumer (0x1016), EMCY, and the CiA 402
// state machine in cyclic synchronous position (mode 8) or torque (mode 10). The motor and
// link are mit::sim::ActuatorModel, driven by the drive's own position loop in CSP and by the
// target torque in CST. RPDOs of types 0..240 are applied at the next SYNC; TPDOs of type 1..240
// go out on every n-th SYNC, types 254/255 whenever their data change.
//
// The drive guards itself: when the host's heartbeat stops for the consumer time, it sends EMCY
// 0x8130 and does what 0x6007 says (1 fault, 2 disable voltage, 3 quick stop); a quick stop
// (0x605A = 1 or 2) decelerates and then switches the power off. A following error beyond
// 0x6065 for longer than 0x6066 is a fault (EMCY 0x8611).
//
// Its defaults are deliberately not the host's wish: mode 1 (profile position), RPDO1 = {6040},
// TPDO1 = {6041}, TPDO2..4 valid and event-driven, no heartbeat; a host that trusts them fails.
//
// Used in process, as the FrameListener of an InProcessBus endpoint, and in sketch-sim, fed
// from a SocketCAN socket. on_frame()/poll() are real-time safe (no allocation); construction
// and inject() are start-up calls.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/core/window.hpp"
#include "sketchbot/hal/can/peer.hpp"
#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/canopen/cia402.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/sim/actuator_model.hpp"

namespace sketchbot::hal::canopen::sim {

struct DriveSpec {
  std::string name;
  std::uint8_t node = 1;
  mit::sim::ActuatorParams plant;              ///< motor + link at the drive's shaft
  double initial_rad = 0;                      ///< shaft angle at power-on
  double counts_per_rad = 10430.378350470453;  ///< the encoder: 65536 counts per turn
  double velocity_units_per_rad_s = 10430.378350470453;
  double rated_torque_nm = 1;  ///< 0x6076; torques are in per mille of it
  double servo_kp = 20;        ///< the drive's own CSP position loop, N·m/rad
  double servo_kd = 1;         ///< N·m·s/rad
  double quick_stop_kd = 2;    ///< braking while stopping, N·m·s/rad
  double stop_time_s = 0.1;    ///< how long a quick stop / fault reaction brakes before power off
  std::string device_name = "sketchbot simulated CiA 402 drive";
  std::uint32_t device_type = 0x00020192;  ///< 0x1000: CiA 402, servo drive
  /// 0x6502, bit (mode - 1): profile position, CSP, CSV, CST by default.
  std::uint32_t supported_modes = (1u << 0) | (1u << 7) | (1u << 8) | (1u << 9);
  /// Objects (by index, every sub-index) this drive lacks: a simpler drive than the usual.
  std::vector<std::uint16_t> absent_objects;
};

enum class FaultKind : std::uint8_t {
  emcy,            ///< the drive raises EMCY `code` (e.g. 0x4310 drive over-temperature): fault
  blocked,         ///< the load jams: the shaft stops moving, so a following error builds up
  silent,          ///< the drive's link is cut: it hears and says nothing; its timers still run
  no_sdo_reply,    ///< SDO requests go unanswered
  late_boot,       ///< the boot-up message comes delay_ns after power-on or a reset
  boot_in_fault,   ///< the drive powers up in Fault (0x603F = code) and needs a fault reset
  fault_persists,  ///< as boot_in_fault, but the cause stays: a fault reset raises it again
};
const char* to_string(FaultKind k) noexcept;

struct Fault {
  FaultKind kind = FaultKind::silent;
  int drive = 0;        ///< index
  Window active{0, 0};  ///< frames the drive has received while it is on (from the first on)
  std::uint16_t code = 0x4310;  ///< emcy, and the error code of boot_in_fault/fault_persists
  std::int64_t delay_ns = 0;    ///< late_boot
};

/// What one drive did, for the tests and sketch-sim's summary.
struct DriveRecord {
  std::uint64_t frames = 0;
  std::uint64_t syncs = 0;
  std::uint64_t sdo_requests = 0;
  std::uint64_t sdo_aborts_sent = 0;
  std::uint64_t tpdos_sent = 0;
  std::uint64_t rpdos_applied = 0;
  std::uint64_t emcy_sent = 0;
  std::uint64_t heartbeats_sent = 0;
  std::uint64_t host_heartbeats = 0;
  std::uint64_t heartbeat_losses = 0;
  std::int64_t last_host_heartbeat_ns = -1;
  std::int64_t enabled_at_ns = -1;       ///< when it last entered Operation enabled
  std::int64_t left_enabled_at_ns = -1;  ///< when it last left Operation enabled
  DriveState left_to = DriveState::switch_on_disabled;
  std::uint16_t last_emcy = 0;
  const char* left_because = "";  ///< "controlword", "heartbeat loss", "following error", ...
};

class DriveSimulator final : public can::SimulatedPeer {
 public:
  DriveSimulator(std::vector<DriveSpec> drives, double substep_s, const Clock& clock);

  /// Where the drives' frames go. Start-up.
  void connect(can::Transport& out) noexcept override { out_ = &out; }
  /// Filters passing NMT, SYNC, the host's heartbeats and every drive's SDO and RPDO ids.
  [[nodiscard]] std::vector<can::Filter> filters() const;
  [[nodiscard]] std::vector<can::Filter> listen_filters() const override { return filters(); }
  /// Powers the drives on: each sends its boot-up (unless late_boot delays it) and enters
  /// pre-operational. Call once the bus is connected.
  void power_on() noexcept override;

  void inject(const Fault& f);

  void on_frame(const can::RxFrame& f) noexcept override;
  /// Advances the motors to the clock's now, runs the timers (heartbeats, boot, stops).
  void poll() noexcept override;

  [[nodiscard]] std::size_t drive_count() const noexcept { return drives_.size(); }
  [[nodiscard]] const DriveSpec& spec(std::size_t i) const noexcept { return drives_[i].spec; }
  [[nodiscard]] DriveState state(std::size_t i) const noexcept { return drives_[i].state; }
  [[nodiscard]] NmtState nmt(std::size_t i) const noexcept { return drives_[i].nmt; }
  [[nodiscard]] const DriveRecord& record(std::size_t i) const noexcept {
    return drives_[i].record;
  }
  [[nodiscard]] const mit::sim::ActuatorModel& model(std::size_t i) const noexcept {
    return drives_[i].model;
  }
  /// An object's value as the drive holds it (raw, up to 32 bits); false if it has none.
  bool object(std::size_t i, ObjectAddress o, std::uint32_t& value) const noexcept;
  /// Sets an object as if a person had configured the drive (start-up; tests).
  bool set_object(std::size_t i, ObjectAddress o, std::uint32_t value) noexcept;

  static constexpr std::size_t kEntries = 160;
  static constexpr std::size_t kMaxMapped = 8;

 private:
  enum Access : std::uint8_t { ro, rw };
  struct Entry {
    std::uint16_t index = 0;
    std::uint8_t sub = 0;
    std::uint8_t size = 0;  ///< bytes; 0 = the device name (a visible string)
    Access access = ro;
    bool mappable = false;
    std::uint32_t value = 0;
    std::uint32_t initial = 0;
  };
  struct Pdo {
    Entry* cob = nullptr;                       ///< 0x14xx/0x18xx sub 1
    Entry* type = nullptr;                      ///< sub 2
    Entry* count = nullptr;                     ///< 0x16xx/0x1Axx sub 0
    std::array<Entry*, kMaxMapped> map{};       ///< subs 1..8
    std::array<Entry*, kMaxMapped> resolved{};  ///< what the map points at
    std::size_t resolved_count = 0;
    std::uint8_t data[8] = {};
    std::uint8_t len = 0;
    bool pending = false;  ///< an RPDO received, not yet applied
    std::uint32_t syncs = 0;
    bool sent_once = false;
  };
  struct Drive {
    DriveSpec spec;
    mit::sim::ActuatorModel model;
    std::array<Entry, kEntries> od{};
    std::size_t entries = 0;
    std::array<Pdo, 4> rpdo{}, tpdo{};
    NmtState nmt = NmtState::boot_up;
    DriveState state = DriveState::not_ready_to_switch_on;
    bool booted = false;
    std::int64_t boot_at_ns = 0;
    std::uint16_t last_controlword = 0;
    double target_rad = 0, target_velocity = 0;
    double target_torque_nm = 0;
    /// The host's offsets (0x60B1, 0x60B2); the velocity one replaces the drive's own
    /// difference of its targets once the host maps it.
    double velocity_offset = 0, torque_offset_nm = 0;
    bool velocity_offset_mapped = false;
    bool have_target = false;
    std::int64_t stop_started_ns = 0;
    std::int64_t following_since_ns = -1;
    bool following_error = false;
    std::int64_t next_heartbeat_ns = 0;
    std::int64_t host_seen_ns = -1;
    bool heartbeat_lost = false;
    // Segmented SDO in progress.
    Entry* sdo_entry = nullptr;
    bool sdo_upload = false, sdo_download = false, sdo_toggle = false;
    std::uint32_t sdo_pos = 0, sdo_size = 0;
    std::uint8_t sdo_buf[8] = {};
    bool blocked = false;
    double blocked_at_rad = 0;
    DriveRecord record;
  };

  void build_dictionary(Drive& d);
  void reset_communication(Drive& d, bool node) noexcept;
  Entry* find(Drive& d, std::uint16_t index, std::uint8_t sub) noexcept;
  const Entry* find(const Drive& d, std::uint16_t index, std::uint8_t sub) const noexcept;
  std::uint32_t value(Drive& d, std::uint16_t index, std::uint8_t sub = 0) noexcept;
  [[nodiscard]] bool active(FaultKind k, std::size_t drive) const noexcept;
  // The code of the first fault of kind k on the drive (0: none).
  [[nodiscard]] std::uint16_t code_of(FaultKind k, std::size_t drive) const noexcept;
  void advance_to(std::int64_t t_ns) noexcept;
  void timers(std::int64_t now) noexcept;
  void handle(std::size_t i, const can::Frame& f, std::int64_t now) noexcept;
  void handle_sdo(Drive& d, const can::Frame& f) noexcept;
  std::uint32_t sdo_write(Drive& d, Entry& e, std::uint32_t v, std::size_t len) noexcept;
  bool resolve(Drive& d, Pdo& p) noexcept;
  void on_sync(Drive& d, std::int64_t now) noexcept;
  void apply_rpdo(Drive& d, Pdo& p) noexcept;
  void send_tpdo(Drive& d, Pdo& p) noexcept;
  void controlword(Drive& d, std::uint16_t cw, std::int64_t now) noexcept;
  void enter(Drive& d, DriveState s, std::int64_t now, const char* why) noexcept;
  void raise(Drive& d, std::uint16_t code) noexcept;
  void refresh_inputs(Drive& d) noexcept;
  [[nodiscard]] mit::sim::MitLaw law(const Drive& d) const noexcept;
  void send(const can::Frame& f) noexcept;

  std::vector<Drive> drives_;
  std::vector<Fault> faults_;
  double substep_s_;
  const Clock& clock_;
  can::Transport* out_ = nullptr;
  std::int64_t t_ns_ = 0;
  bool started_ = false;
  std::uint64_t send_failures_ = 0;
};

}  // namespace sketchbot::hal::canopen::sim
