// The `socketcan` backend as the config builds it: a SocketCAN socket on the configured
// interface, optionally recorded to a candump log (a can::Rig without a peer), carrying an
// mit::MitCanBackend.
#pragma once

#include "sketchbot/core/rt_annotations.hpp"

#include <memory>
#include <string>

#include "sketchbot/hal/can/rig.hpp"
#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/mit/mit_backend.hpp"

namespace sketchbot::hal::socketcan {

class SocketCanBackend final : public Backend {
 public:
  /// `clock` keeps the reply deadlines and stamps the candump log; it must outlive the backend.
  SocketCanBackend(std::string iface, mit::MitBackendOptions options, std::string record_candump,
                   const Clock& clock);
  ~SocketCanBackend() override { close(); }

  [[nodiscard]] std::string_view name() const noexcept override { return "socketcan"; }
  [[nodiscard]] std::size_t joint_count() const noexcept override { return options_.joints.size(); }
  [[nodiscard]] CommandInterface command_interface() const noexcept override {
    return CommandInterface::effort;
  }
  [[nodiscard]] Pacing pacing() const noexcept override { return Pacing::sleep; }

  Result<> configure() override;
  Result<> activate() override {
    return mit_ ? mit_->activate() : fail("socketcan: activate() before configure()");
  }
  Status read(JointState& state) noexcept SKETCHBOT_NONBLOCKING override {
    return mit_ ? mit_->read(state) : Status::fault;
  }
  Status write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING override {
    return mit_ ? mit_->write(command) : Status::fault;
  }
  Result<> deactivate() override { return mit_ ? mit_->deactivate() : ok(); }
  void close() noexcept override;
  [[nodiscard]] BackendReport report() const override {
    return mit_ ? mit_->report() : BackendReport{};
  }

  /// After configure().
  [[nodiscard]] mit::MitCanBackend& mit() noexcept { return *mit_; }

 private:
  mit::MitBackendOptions options_;
  const Clock& clock_;
  can::Rig rig_;
  std::unique_ptr<mit::MitCanBackend> mit_;
};

}  // namespace sketchbot::hal::socketcan
