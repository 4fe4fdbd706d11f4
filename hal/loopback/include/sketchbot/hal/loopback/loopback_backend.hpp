// The `loopback` backend: the MIT backend talking to simulated actuators over CAN.
//
// bus "inprocess" (the embedded default): the backend and an ActuatorSimulator share an
// InProcessBus; the simulator answers within the backend's send, stepping its physics to the
// loop's clock. With a VirtualClock the run is lock-step and as fast as it computes; the
// frames are the same MIT frames a real bus would carry.
// bus "<iface>" (e.g. vcan0): the same simulator on its own SocketCAN socket, served by a
// thread of its own, and the backend on another socket: real kernel CAN, one process.
// Both are a can::Rig (hal/can/rig.hpp) with the simulator as its peer.
// The simulator is reachable for fault injection (simulator(), before activate() or between
// cycles on the in-process bus). Pacing: lockstep on the in-process bus under a virtual clock,
// else sleep (the loop's own timer).
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <memory>
#include <string>
#include <vector>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/can/rig.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/mit_backend.hpp"
#include "sketchbot/hal/mit/sim/actuator_sim.hpp"

namespace sketchbot::hal::loopback {

struct LoopbackOptions {
  mit::MitBackendOptions mit;
  std::vector<mit::sim::SimJoint> sim_joints;  ///< same order as mit.joints
  double sim_substep_s = 0.0005;
  std::string bus = "inprocess";        ///< or a CAN interface name
  std::string record_candump;           ///< "" = no traffic log
  std::vector<mit::sim::Fault> faults;  ///< injected into the simulator at configure()
};

class LoopbackBackend final : public Backend {
 public:
  /// `clock` paces the simulator (the loop's clock: virtual or monotonic); it must outlive
  /// the backend. On a CAN interface the simulator always runs on the monotonic clock.
  LoopbackBackend(LoopbackOptions options, const Clock& clock);
  ~LoopbackBackend() override;

  [[nodiscard]] std::string_view name() const noexcept override { return "loopback"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return opt_.mit.joints.size(); }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return CommandInterface::effort;
  }
  [[nodiscard]] Pacing pacing() const noexcept override {
    return opt_.bus == "inprocess" && clock_.is_virtual() ? Pacing::lockstep : Pacing::sleep;
  }

  Result<> configure() override;
  Result<> activate() override;
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override {
    return mit_ ? mit_->read(state) : Status::fault;
  }
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override {
    return mit_ ? mit_->write(command) : Status::fault;
  }
  Result<> deactivate() override;
  void close() noexcept override;
  /// The MIT backend's report, plus what the simulator itself says of each joint at the end:
  /// `sim.<joint>.motor_on` (1: still in motor mode on the actuator's side).
  [[nodiscard]] BackendReport report() const override;

  /// After configure().
  [[nodiscard]] mit::MitCanBackend& mit() noexcept { return *mit_; }
  [[nodiscard]] mit::sim::ActuatorSimulator& simulator() noexcept { return *sim_; }

 private:
  LoopbackOptions opt_;
  const Clock& clock_;
  can::Rig rig_;  ///< the bus, the simulator's thread on an interface, the recording
  std::unique_ptr<mit::sim::ActuatorSimulator> sim_;
  std::unique_ptr<mit::MitCanBackend> mit_;
};

}  // namespace sketchbot::hal::loopback
