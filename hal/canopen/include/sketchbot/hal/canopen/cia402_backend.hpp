// N CiA 402 servo drives on one CAN transport (any: SocketCAN, the in-process bus, a recording
// wrapper), as a CANopen master drives them in a cyclic synchronous mode. docs/can.md has the
// objects, the timing and what each fault does.
//
// Joint ↔ drive, as the MIT side: shaft = direction·gear·q + offset (rad);
//   position counts = counts_per_rad·shaft, velocity units = velocity_units_per_rad_s·shaft rate,
//   torque per mille of the drive's rated torque (0x6076, read at configure()) =
//   τ/(direction·gear).
//
// configure(): NMT reset communication to each drive and its boot-up awaited (a late one too,
//   up to boot_timeout); the device type (0x1000) must say CiA 402 and the mode must be one the
//   drive supports (0x6502). Then by SDO, every value read back: the mode (0x6060), the
//   interpolation period (0x60C2), following-error window and time (0x6065/0x6066), software
//   position limits (0x607D) and maximum speed (0x607F) from the joint's limits, the reaction to
//   a lost host (0x6007) and the quick stop (0x605A), the drive's heartbeat (0x1017), its
//   consumer of the host's heartbeat switched off for now (0x1016), every PDO disabled, then
//   RPDO1 = {controlword, target position (CSP) | target torque (CST)}, TPDO1 = {statusword,
//   position}, TPDO2 = {velocity, torque}, all synchronous (type 1). The drives stay
//   pre-operational: nothing moves, nothing is cyclic.
// activate(): the drive's heartbeat consumer is set to the host's heartbeat with the stated
//   timeout (0x1016 = host node << 16 | ms), NMT start, the host's heartbeat begins, then each
//   drive is walked Shutdown → Switch on → Enable operation (fault reset first where it shows
//   Fault), confirmed by its statusword, the target seeded with the drive's own position.
// write() (one cycle): every RPDO, then one SYNC, the host heartbeat when due, then the TPDOs
//   awaited up to reply_timeout. read(): what arrived, heartbeats and EMCY included. Faults
//   latch until activate(): a drive no longer in Operation enabled, an EMCY, a drive silent for
//   silent_cycles cycles or without heartbeat for drive_heartbeat_timeout, a drive that
//   rebooted or left NMT operational, bus-off, a non-finite command (never sent).
// deactivate(): each drive that answers is walked Disable operation → Shutdown → Disable
//   voltage to Switch on disabled, confirmed; then its heartbeat consumer is switched off and it
//   is put back to pre-operational. A drive that cannot be confirmed is named in the error, with
//   how it guards itself.
// read()/write() are real-time safe (the waits are this backend's own I/O).
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <array>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/can/bus_load.hpp"
#include "sketchbot/hal/can/transport.hpp"
#include "sketchbot/hal/canopen/canopen_codec.hpp"
#include "sketchbot/hal/canopen/cia402.hpp"
#include "sketchbot/hal/canopen/sdo_client.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::canopen {

/// Modes of operation (0x6060) we drive in.
enum class Cia402Mode : std::int8_t {
  csp = 8,   ///< cyclic synchronous position: the drive's own servo closes the loop
  cst = 10,  ///< cyclic synchronous torque: the host runs the impedance law and the PID
};
const char* to_string(Cia402Mode m) noexcept;

struct Cia402JointSpec {
  std::string name;
  std::uint8_t node = 1;
  int direction = 1;
  double gear_ratio = 1;
  double offset_rad = 0;
  double counts_per_rad = 10430.378350470453;  ///< 65536 counts per turn
  double velocity_units_per_rad_s = 10430.378350470453;
  double following_error_rad = 0.05;  ///< at the joint; 0x6065 in counts
  double min_rad = -3, max_rad = 3;   ///< the joint's limits; 0x607D
  double max_speed_rad_s = 6;         ///< 0x607F
};

/// What activate() does with a drive it finds in Fault (backend.fault_reset).
enum class FaultReset : std::uint8_t {
  never,        ///< refuse, naming the drive's error code: a person clears the cause
  on_activate,  ///< one fault reset per drive; a drive in Fault again after it is refused
};

struct Cia402Options {
  std::vector<Cia402JointSpec> joints;
  Cia402Mode mode = Cia402Mode::csp;
  FaultReset fault_reset = FaultReset::never;
  std::uint8_t host_node = 0x7F;             ///< the host's heartbeat goes out on 0x700 + this
  int host_heartbeat_ms = 20;                ///< how often the host sends it
  int heartbeat_timeout_ms = 50;             ///< the drives' consumer time for it (0x1016)
  int drive_heartbeat_ms = 50;               ///< each drive's producer time (0x1017)
  int drive_heartbeat_timeout_ms = 150;      ///< the host's consumer time for the drives
  int following_error_timeout_ms = 20;       ///< 0x6066
  std::int16_t abort_connection_option = 3;  ///< 0x6007: 3 = quick stop
  std::int16_t quick_stop_option = 2;        ///< 0x605A: 2 = quick-stop ramp, then power off
  int silent_cycles = 5;  ///< above the supervisor's feedback timeout (3), as on MIT
  std::int64_t reply_timeout_ns = 2'000'000;
  std::int64_t sdo_timeout_ns = 50'000'000;
  std::int64_t boot_timeout_ns = 2'000'000'000;
  std::int64_t state_timeout_ns = 1'000'000'000;  ///< for the whole walk of activate/deactivate
  double bitrate_bit_s = 1e6;
  double period_s = 0.01;
  /// The feed-forward offsets in a second RPDO (backend.offsets): velocity offset 0x60B1 (the
  /// command's velocity; CSP) and torque offset 0x60B2 (the joint model's torque; CSP and CST,
  /// where the target torque then carries the rest). false (the default): RPDO1 alone, as
  /// drives without them need.
  bool offsets = false;
};

enum class Cia402Fault : std::uint8_t {
  none,
  left_enabled,    ///< the statusword shows the drive left Operation enabled
  emcy,            ///< the drive sent an emergency
  silent_drive,    ///< no TPDO for silent_cycles cycles
  heartbeat_lost,  ///< no heartbeat within drive_heartbeat_timeout
  nmt_state,       ///< the drive rebooted or left NMT operational
  bus_off,
  non_finite_command,
  transport,
};
const char* to_string(Cia402Fault f) noexcept;

struct Cia402JointHealth {
  std::uint64_t tpdos = 0;
  std::uint64_t missed = 0;
  int consecutive_missed = 0;
  std::uint64_t heartbeats = 0;
  std::uint64_t emcy = 0;
  std::uint16_t last_emcy = 0;
  std::uint16_t statusword = 0;
  NmtState nmt = NmtState::boot_up;
  std::uint64_t clamped = 0;  ///< targets cut to the drive's integer range
};

class Cia402Backend final : public Backend {
 public:
  /// `transport` must pass each drive's TPDO1/2, SDO response, EMCY and heartbeat ids
  /// (filters()) and error frames; it and `clock` must outlive the backend. `idle` is called
  /// in start-up waits (an in-process simulation steps there).
  Cia402Backend(std::string name, Cia402Options options, can::Transport& transport, Clock& clock,
                Pacing pacing = Pacing::sleep, std::function<void()> idle = {});

  /// The receive filters a transport for these drives needs.
  static std::vector<can::Filter> filters(const Cia402Options& o);

  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return n_; }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return opt_.mode == Cia402Mode::csp ? CommandInterface::position : CommandInterface::effort;
  }
  [[nodiscard]] Pacing pacing() const noexcept override { return pacing_; }

  Result<> configure() override;
  Result<> activate() override;
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override;
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override;
  Result<> deactivate() override;
  void close() noexcept override {}
  [[nodiscard]] BackendReport report() const override;

  [[nodiscard]] Cia402Fault fault() const noexcept { return fault_; }
  [[nodiscard]] int fault_joint() const noexcept { return fault_joint_; }
  /// "elbow (node 3): EMCY following error (0x8611)" — not real-time safe.
  [[nodiscard]] std::string describe_fault() const;
  [[nodiscard]] const Cia402JointHealth& joint_health(std::size_t i) const noexcept {
    return health_[i];
  }
  [[nodiscard]] DriveState drive_state(std::size_t i) const noexcept {
    return decode_statusword(health_[i].statusword);
  }
  /// The device name each drive gave (0x1008), "" where it has none.
  [[nodiscard]] const std::vector<std::string>& device_names() const noexcept { return names_; }
  [[nodiscard]] const Cia402Options& options() const noexcept { return opt_; }
  [[nodiscard]] const SdoStats& sdo_stats() const noexcept { return sdo_.stats(); }
  /// The cyclic bus load, from the first cycle after activate() (start-up's SDO traffic is
  /// not in it).
  [[nodiscard]] const can::BusLoadMeter& bus_load() const noexcept { return load_; }

 private:
  void handle(const can::RxFrame& rx) noexcept;
  void latch(Cia402Fault f, int joint) noexcept;
  void cycle(bool collect) noexcept;
  void heartbeat_if_due(std::int64_t now) noexcept;
  Result<> configure_drive(std::size_t i);
  Result<> configure_pdos(std::size_t i);
  Result<> wait_boot(std::int64_t deadline_ns);
  Result<> walk(DriveGoal goal, std::uint32_t joints, std::uint32_t& reached_mask);
  void wait_ns(std::int64_t ns);
  std::string who(std::size_t i) const;
  std::int32_t to_counts(std::size_t i, double q) noexcept;
  std::int16_t to_per_mille(std::size_t i, double motor_nm) noexcept;
  std::int32_t clamp_velocity(std::size_t i, double motor_rad_s) noexcept;
  void encode_rpdo(std::size_t i, std::uint16_t cw) noexcept;

  std::string name_;
  Cia402Options opt_;
  can::Transport& tx_;
  Clock& clock_;
  Pacing pacing_;
  std::function<void()> idle_;
  SdoClient sdo_;
  std::size_t n_ = 0;
  bool configured_ = false, active_ = false;
  Result<> map_pdo(std::uint8_t n, std::uint16_t comm, std::uint16_t map, std::uint32_t id,
                   const std::uint32_t (&entries)[2]);
  std::array<can::Frame, kMaxJoints> rpdo_{}, rpdo2_{};
  std::array<std::int32_t, kMaxJoints> velocity_offset_{};
  std::array<std::int16_t, kMaxJoints> torque_offset_{};
  std::array<std::int32_t, kMaxJoints> target_{};
  std::array<std::int16_t, kMaxJoints> torque_{};
  std::array<std::uint16_t, kMaxJoints> cw_{};
  std::array<std::int32_t, kMaxJoints> pos_{};
  std::array<std::int32_t, kMaxJoints> vel_{};
  std::array<std::int16_t, kMaxJoints> tq_{};
  std::array<bool, kMaxJoints> got1_{}, got2_{}, have_state_{}, booted_{};
  std::array<std::int64_t, kMaxJoints> stamp_ns_{}, heartbeat_ns_{};
  std::array<double, kMaxJoints> rated_nm_{};
  std::vector<std::string> warnings_;  ///< configure()'s: objects a drive lacks and can do without
  // The drive's error code (0x603F, read by SDO), for a message; 0 if it cannot be read.
  std::uint16_t error_code(std::size_t i);
  std::array<Cia402JointHealth, kMaxJoints> health_{};
  std::vector<std::string> names_;
  std::int64_t next_heartbeat_ns_ = 0;
  std::uint64_t cycles_ = 0, error_frames_ = 0, unexpected_ = 0, host_heartbeats_ = 0;
  bool bus_off_ = false;
  can::BusLoadMeter load_;
  Cia402Fault fault_ = Cia402Fault::none;
  int fault_joint_ = -1;
  std::uint16_t fault_emcy_ = 0;
  DriveState fault_state_ = DriveState::operation_enabled;
};

}  // namespace sketchbot::hal::canopen
