// N MIT-protocol actuators on one CAN transport (any: SocketCAN, the in-process bus, a
// recording wrapper). The `socketcan` and `loopback` backends are this over their transports.
//
// Per joint: a CAN id, the id its replies come back on, direction, gear ratio, offset, the
// actuator's ranges and reply variant. Joint ↔ actuator (the actuator's output shaft):
//   p_act = direction·gear·q + offset     v_act = direction·gear·q̇
//   τ_act = τ/(direction·gear)           kp_act = kp/gear², kd_act = kd/gear²
//
// One cycle: write() sends every joint's command and collects the replies. Joints that share
// a reply id are never asked at the same time (their replies would collide on the bus): they
// go in successive slots, each slot waits for its replies up to reply_timeout. read() picks up
// anything that arrived since (late replies are counted and dropped, error frames are
// decoded) and returns the newest state. A joint without a reply is `degraded`; after
// silent_cycles cycles in a row it is a fault, as are bus-off, a saturated position/velocity
// code and a non-finite command (which is never sent). Faults latch until activate().
//
// activate() enters motor mode (0xFC) joint by joint and needs every reply; deactivate()
// exits it (0xFD) on all joints and reports those that did not confirm.
// read()/write() are real-time safe (the waits are this backend's own I/O). Reply deadlines
// are kept on the clock the backend is given (the loop's).
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/can/bus_load.hpp"
#include "sketchbot/hal/can/transport.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/mit_codec.hpp"

namespace sketchbot::hal::mit {

struct MitJointSpec {
  std::string name;
  std::string model;  ///< the actuator's model name, for messages (e.g. "AK80-9")
  std::uint32_t can_id = 1;
  std::uint32_t reply_id = 0;
  int direction = 1;
  double gear_ratio = 1;
  double offset_rad = 0;
  mit::MitRanges ranges;
  mit::MitVariant variant = mit::MitVariant::cubemars;
};

struct MitBackendOptions {
  std::vector<MitJointSpec> joints;
  int silent_cycles = 3;                      ///< missed replies in a row that make a fault
  std::int64_t reply_timeout_ns = 2'000'000;  ///< per slot
  std::int64_t activate_timeout_ns = 100'000'000;
  double bitrate_bit_s = 1e6;  ///< for the bus-load figure
  double period_s = 0.01;
};

enum class MitFault : std::uint8_t {
  none,
  silent_joint,        ///< no reply for silent_cycles cycles
  bus_off,             ///< the controller reported bus-off
  saturated_reply,     ///< a reply's position or velocity code sat at its range end
  non_finite_command,  ///< NaN/inf in a command: nothing was sent
  transport,           ///< the interface went down or failed
};
const char* to_string(MitFault f) noexcept;

struct MitJointHealth {
  std::uint64_t replies = 0;
  std::uint64_t missed = 0;  ///< cycles without a reply
  int consecutive_missed = 0;
  std::uint64_t late = 0;         ///< replies that came after their slot
  std::uint64_t clamped = 0;      ///< commands the codec had to clamp
  std::uint64_t would_block = 0;  ///< commands the transport could not queue
  bool has_temperature = false;
  double temperature_c = 0;
  bool has_error_code = false;
  std::uint8_t error_code = 0;
};

struct MitBusHealth {
  std::uint64_t cycles = 0;
  std::uint64_t parse_errors = 0;  ///< frames on a reply id that did not parse
  std::uint64_t unexpected = 0;    ///< replies naming no joint of ours
  std::uint64_t error_frames = 0;
  std::uint64_t bus_off_events = 0;
  std::uint64_t restarts = 0;
  std::uint64_t error_passive = 0;
  bool bus_off = false;
  can::BusLoadMeter load;
};

class MitCanBackend final : public Backend {
 public:
  /// The transport and the clock must outlive the backend; the transport's filters pass the
  /// reply ids (and error frames). `pacing` is what the transport allows: lockstep on an
  /// in-process bus under a virtual clock, else sleep.
  MitCanBackend(std::string name, MitBackendOptions options, can::Transport& transport,
                const Clock& clock, Pacing pacing = Pacing::sleep);

  [[nodiscard]] std::string_view name() const noexcept override { return name_; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return n_; }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return CommandInterface::effort;
  }
  [[nodiscard]] Pacing pacing() const noexcept override { return pacing_; }

  Result<> configure() override;
  Result<> activate() override;
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override;
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override;
  Result<> deactivate() override;
  void close() noexcept override {}
  /// The fault (describe_fault()), the bus load line, and the bus and per-joint counters.
  [[nodiscard]] BackendReport report() const override;

  /// Start-up tool: zero joint i's position where it stands (exit motor mode, then 0xFE).
  Result<> set_zero(std::size_t joint);

  [[nodiscard]] MitFault fault() const noexcept { return fault_; }
  /// The joint the fault concerns, or -1.
  [[nodiscard]] int fault_joint() const noexcept { return fault_joint_; }
  /// "RElbowRoll (CAN id 0x004): no reply for 3 cycles" — not real-time safe.
  [[nodiscard]] std::string describe_fault() const;
  [[nodiscard]] const MitJointHealth& joint_health(std::size_t i) const noexcept {
    return health_[i];
  }
  [[nodiscard]] const MitBusHealth& bus_health() const noexcept { return bus_; }
  [[nodiscard]] const MitBackendOptions& options() const noexcept { return opt_; }

 private:
  void handle(const can::RxFrame& rx) noexcept;
  void latch(MitFault f, int joint) noexcept;
  /// Sends `frames_` of the joints in `slot` and waits for their replies.
  void exchange(const std::vector<std::size_t>& slot, std::int64_t timeout_ns) noexcept;
  Result<> special_all(mit::MitSpecial s, const char* what);

  std::string name_;
  MitBackendOptions opt_;
  can::Transport& tx_;
  const Clock& clock_;
  Pacing pacing_;
  std::size_t n_ = 0;
  std::vector<std::vector<std::size_t>> slots_;  // built by configure()
  std::array<can::Frame, kMaxJoints> frames_{};
  std::array<bool, kMaxJoints> pending_{};
  std::array<bool, kMaxJoints> answered_{};
  std::array<mit::MitReply, kMaxJoints> last_{};
  std::array<bool, kMaxJoints> have_state_{};
  std::array<std::int64_t, kMaxJoints> stamp_ns_{};
  std::array<MitJointHealth, kMaxJoints> health_{};
  MitBusHealth bus_;
  MitFault fault_ = MitFault::none;
  int fault_joint_ = -1;
  bool configured_ = false;
};

}  // namespace sketchbot::hal::mit
