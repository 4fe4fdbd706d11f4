// A simulated peer on a CAN bus (can::Rig carries it): the MIT actuators' simulator and the
// CiA 402 drives' are each one.
#pragma once

#include <vector>

#include "sketchbot/hal/can/inprocess_bus.hpp"

namespace sketchbot::hal::can {

/// A simulated device set on the bus: the frames it listens to, where it answers, and its own
/// timers (poll()). on_frame() and poll() are real-time safe.
class SimulatedPeer : public FrameListener {
 public:
  [[nodiscard]] virtual std::vector<Filter> listen_filters() const = 0;
  virtual void connect(Transport& out) noexcept = 0;
  virtual void poll() noexcept = 0;
  /// Called once the rig listens (drives send their boot-up); nothing by default.
  virtual void power_on() noexcept {}
};

}  // namespace sketchbot::hal::can
