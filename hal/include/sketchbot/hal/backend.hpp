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
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <string_view>

namespace sketchbot::hal {

inline constexpr std::size_t kMaxJoints = 8;

/// Result of a cyclic call. degraded: this cycle's data is incomplete (a missed reply, a
/// dropped frame) but the backend can go on; fault: it cannot, the supervisor must stop.
enum class Status : std::uint8_t { ok, degraded, fault };
std::string_view to_string(Status s) noexcept;

/// What the backend's actuators take as a command.
enum class CommandInterface : std::uint8_t {
  effort,    ///< torque (N·m): the PID closes the loop on the host
  position,  ///< target angle (rad): the actuator's own servo closes it (NAO)
};

struct JointState {
  std::array<double, kMaxJoints> position_rad{};
  std::array<double, kMaxJoints> velocity_rad_s{};
  std::array<double, kMaxJoints> effort_nm{};
  /// When the newest part of the state arrived: the transport's receive stamp (SocketCAN:
  /// the kernel's, CLOCK_REALTIME; in process: the loop's clock). 0 = not known.
  std::uint64_t stamp_ns = 0;
};

struct JointCommand {
  std::array<double, kMaxJoints> position_rad{};
  std::array<double, kMaxJoints> velocity_rad_s{};
  std::array<double, kMaxJoints> effort_nm{};
  /// Actuator gains for backends that run an impedance law (MIT protocol); 0 = pure effort.
  std::array<double, kMaxJoints> kp{};
  std::array<double, kMaxJoints> kd{};
};

/// Outcome of a start-up step: ok, or a message saying what went wrong.
struct StepResult {
  bool ok = true;
  std::string message;
  static StepResult success() { return {}; }
  static StepResult failure(std::string m) { return {false, std::move(m)}; }
};

class Backend {
 public:
  virtual ~Backend() = default;

  [[nodiscard]] virtual std::string_view name() const noexcept = 0;
  [[nodiscard]] virtual std::size_t joint_count() const noexcept = 0;
  [[nodiscard]] virtual CommandInterface command_interface() const noexcept = 0;
  /// True when the hardware paces the loop (NAO DCM, LoLA): read() then waits for the tick.
  [[nodiscard]] virtual bool owns_clock() const noexcept = 0;

  virtual StepResult configure() = 0;
  virtual StepResult activate() = 0;
  /// Real-time safe.
  virtual Status read(JointState& state) noexcept = 0;
  /// Real-time safe.
  virtual Status write(const JointCommand& command) noexcept = 0;
  virtual StepResult deactivate() = 0;
  virtual void close() noexcept = 0;
};

}  // namespace sketchbot::hal
