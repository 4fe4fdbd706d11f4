// The hardware abstraction layer's one interface: a backend drives up to kMaxJoints joints.
//
// Lifecycle (after ros2_control's hardware components):
//   configure()  start-up: open devices, allocate, may fail with a message
//   activate()   energise: motor mode / stiffness on
//   read()/write()  once per cycle, real-time safe: no allocation, no exceptions, no locks,
//                   no printing; the status says how it went
//   deactivate() de-energise: motors off / stiffness off
//   close()      release everything
// Joint arrays are fixed-size and indexed in the config's joint order.
//
// Pacing: who sets the loop's tick (docs/architecture.md).
//   sleep     the loop sleeps to absolute deadlines on the monotonic clock (CAN actuators)
//   lockstep  the loop advances a virtual clock one period per cycle (simulation)
//   hardware  read() blocks until the device's own tick (NAO DCM, LoLA); the loop takes the
//             measured time between ticks as the cycle's dt
// Backends read time only from the clock they were given, never the system clock directly.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/core/limits.hpp"
#include "sketchbot/core/result.hpp"

namespace sketchbot::hal {

using sketchbot::kMaxJoints;  // core/limits.hpp

/// Result of a cyclic call. degraded: this cycle's data is incomplete (a missed reply, a
/// dropped frame) but the backend can go on; fault: it cannot, the supervisor must stop.
enum class [[nodiscard]] Status : std::uint8_t{ok, degraded, fault};
std::string_view to_string(Status s) noexcept;
/// The worse of two statuses.
constexpr Status worst(Status a, Status b) noexcept {
  return static_cast<std::uint8_t>(a) > static_cast<std::uint8_t>(b) ? a : b;
}

/// What the backend's actuators take as a command.
enum class CommandInterface : std::uint8_t {
  effort,    ///< torque (N·m): the PID closes the loop on the host
  position,  ///< target angle (rad) and stiffness: the actuator's own servo closes it (NAO)
};

enum class Pacing : std::uint8_t { sleep, lockstep, hardware };
std::string_view to_string(Pacing p) noexcept;
/// The one rule of clocks and pacing: a lock-step backend (the simulated actuators on the
/// in-process bus) needs the virtual clock, a backend paced by the loop's timer needs the real
/// one; a backend paced by its hardware takes either. Why a clock does not fit, or null when it
/// does. The loop refuses to start on a misfit; the programs say it before bringing the arm up.
const char* clock_misfit(Pacing p, bool virtual_clock) noexcept;

struct JointState {
  std::array<double, kMaxJoints> position_rad{};
  std::array<double, kMaxJoints> velocity_rad_s{};
  std::array<double, kMaxJoints> effort_nm{};
  /// When the *oldest* part of the state arrived, on the loop's clock (the Clock it was given): the
  /// stalest joint sets it, so the supervisor sees its age. 0 = not known.
  std::uint64_t stamp_ns = 0;
  /// Bit i set: joint i's value is not fresh this cycle (no reply, nothing measured yet).
  std::uint32_t stale_joints = 0;
  /// The hottest joint, where the backend measures temperature (NAO): its index (-1: not
  /// known), temperature (°C) and the robot's temperature status of the hottest by status
  /// (0 normal, 1 hot, 2 very hot, 3 critical).
  std::int8_t hottest_joint = -1;
  std::uint8_t hottest_status = 0;
  double hottest_c = 0;
  /// The robot's buttons that are down (raw, not debounced): Button bits. 0 where a backend
  /// has none.
  std::uint8_t buttons = 0;
};

/// JointState::buttons (NAO: LoLA's Touch array, the DCM's Head/Touch and ChestBoard keys).
namespace button {
inline constexpr std::uint8_t chest = 1, head_front = 2, head_middle = 4, head_rear = 8;
/// The ones that pause, go on and (held) stop a drawing.
inline constexpr std::uint8_t operator_mask = chest | head_front;
}  // namespace button

struct JointCommand {
  std::array<double, kMaxJoints> position_rad{};
  std::array<double, kMaxJoints> velocity_rad_s{};
  std::array<double, kMaxJoints> effort_nm{};
  /// Actuator gains for backends that run an impedance law (MIT protocol); 0 = pure effort.
  std::array<double, kMaxJoints> kp{};
  std::array<double, kMaxJoints> kd{};
  /// Position backends (NAO servos): the joint's stiffness, 0 (limp) to 1 (full torque).
  std::array<double, kMaxJoints> stiffness{};
  /// The joint model's torque for the reference (the feed-forward's inertia, friction and
  /// weight terms): on effort backends already inside effort_nm, where a drive that takes it
  /// apart gets it as its torque offset (CiA 402 0x60B2); position backends that take a torque
  /// offset send it so (CiA 402 CSP), the others ignore it.
  std::array<double, kMaxJoints> model_nm{};
};

/// What a backend can say about itself after (or between) runs, for people: the fault that
/// stopped it, one-line summaries, and named counters (start-up code; allocates).
struct BackendReport {
  std::string fault;               ///< "" when there is none
  std::vector<std::string> lines;  ///< e.g. "bus: load mean 12.0 %, max 13.1 % of 1000 kbit/s"
  /// What configure() found and went on without (a drive lacking an object it can do
  /// without), for the operator: printed as "warning: ..." before the drawing.
  std::vector<std::string> warnings;
  std::vector<std::pair<std::string, double>> counters;
};

class Backend {
 public:
  virtual ~Backend() = default;

  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] virtual std::size_t joint_count() const noexcept = 0;
  [[nodiscard]] virtual CommandInterface command_interface() const noexcept = 0;
  [[nodiscard]] virtual Pacing pacing() const noexcept = 0;

  virtual Result<> configure() = 0;
  virtual Result<> activate() = 0;
  /// Real-time safe. With hardware pacing it blocks until the device's next tick.
  virtual Status read(JointState& state) noexcept = 0;
  /// Real-time safe.
  virtual Status write(const JointCommand& command) noexcept = 0;
  virtual Result<> deactivate() = 0;
  virtual void close() noexcept = 0;

  /// Diagnostics; not real-time safe. The default says nothing.
  [[nodiscard]] virtual BackendReport report() const { return {}; }
};

}  // namespace sketchbot::hal
