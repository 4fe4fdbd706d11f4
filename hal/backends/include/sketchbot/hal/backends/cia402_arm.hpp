// The CiA 402 arm as a set-up builds it (backend protocol cia402): a canopen::Cia402Backend on
// its transport, and, for the loopback backend, the simulated drives it talks to.
//
//   socketcan:          a SocketCAN socket on the interface; real drives (or sketch-sim) answer
//   loopback, inprocess: the drives simulated on an in-process bus, stepped on the loop's clock
//                        (lock-step under a virtual clock)
//   loopback, <iface>:  the simulated drives on their own SocketCAN socket, served by a thread
//                        of their own, and the backend on another: real kernel CAN, one process
// The traffic can be recorded to a candump log (record_candump). The bus, the drives' thread
// and the recording are a can::Rig (hal/can/rig.hpp) with the simulated drives as its peer.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <memory>
#include <string>
#include <vector>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/can/rig.hpp"
#include "sketchbot/hal/canopen/cia402_backend.hpp"
#include "sketchbot/hal/canopen/sim/drive_sim.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::backends {

struct Cia402ArmOptions {
  std::string type = "socketcan";  ///< or "loopback" (for messages and report)
  std::string bus = "inprocess";   ///< the in-process bus, or a CAN interface
  bool simulate = false;           ///< run the simulated drives here
  canopen::Cia402Options drives;
  std::vector<canopen::sim::DriveSpec> sim_drives;  ///< with simulate, one per joint
  std::vector<canopen::sim::Fault> faults;          ///< injected at configure()
  double sim_substep_s = 0.0005;
  std::string record_candump;
};

class Cia402Arm final : public Backend {
 public:
  /// `clock` is the loop's; it must outlive the backend. Simulated drives on a CAN interface
  /// run on the monotonic clock.
  Cia402Arm(Cia402ArmOptions options, Clock& clock);
  ~Cia402Arm() override;

  [[nodiscard]] std::string_view name() const noexcept override { return opt_.type; }
  [[nodiscard]] std::size_t joint_count() const noexcept override {
    return opt_.drives.joints.size();
  }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return opt_.drives.mode == canopen::Cia402Mode::csp ? CommandInterface::position
                                                        : CommandInterface::effort;
  }
  [[nodiscard]] Pacing pacing() const noexcept override {
    return opt_.simulate && opt_.bus == "inprocess" && clock_.is_virtual() ? Pacing::lockstep
                                                                           : Pacing::sleep;
  }

  Result<> configure() override;
  Result<> activate() override {
    return drives_ ? drives_->activate() : fail(opt_.type + ": activate() before configure()");
  }
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override {
    return drives_ ? drives_->read(state) : Status::fault;
  }
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override {
    return drives_ ? drives_->write(command) : Status::fault;
  }
  Result<> deactivate() override { return drives_ ? drives_->deactivate() : ok(); }
  void close() noexcept override;
  /// The backend's report and, with simulated drives, what each drive itself says at the end:
  /// `sim.<joint>.enabled` (1: still in Operation enabled on the drive's side).
  [[nodiscard]] BackendReport report() const override;

  /// After configure().
  [[nodiscard]] canopen::Cia402Backend& drives() noexcept { return *drives_; }
  /// After configure(), with simulate.
  [[nodiscard]] canopen::sim::DriveSimulator& simulator() noexcept { return *sim_; }

 private:
  Cia402ArmOptions opt_;
  Clock& clock_;
  MonotonicClock monotonic_;  ///< the drives' deadlines on an interface
  can::Rig rig_;
  std::unique_ptr<canopen::sim::DriveSimulator> sim_;
  std::unique_ptr<canopen::Cia402Backend> drives_;
};

}  // namespace sketchbot::hal::backends
