// Bring-up: the run's clock, the backend on it and the signals that stop it under control, made
// the same way by sketchd, the teach-in and sketch-jitter before the arm moves. Start-up code.
#pragma once

#include <memory>

#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::tools {

class BringUp {
 public:
  /// `real`: the monotonic clock, else the virtual (lock-step) one.
  explicit BringUp(bool real) : real_(real) {}
  BringUp(const BringUp&) = delete;
  BringUp& operator=(const BringUp&) = delete;

  /// The set-up's backend on this clock, which must fit it (hal::clock_misfit). Prints
  /// "PROGRAM: why" and returns the exit code: 1 when the backend cannot be made, 2 when the
  /// clock does not fit it; 0 when it is up.
  int make_backend(const hal::backends::Setup& setup, const char* program);
  /// The same for a backend made by the caller on clock() (sketch-jitter's mock).
  int adopt(std::unique_ptr<hal::Backend> backend, const char* program);
  /// From here on SIGINT, SIGTERM, SIGHUP and SIGQUIT call `stop` (a controlled stop), Ctrl-Z
  /// calls `pause` or is ignored, and SIGUSR1 calls `toggle` where given.
  static void install_signals(void (*stop)(int), void (*pause)(int) = nullptr,
                              void (*toggle)(int) = nullptr);

  /// The arm powered: configure() and activate(), each failure said as "PROGRAM: configure:
  /// why" and the backend closed (deactivated first when activate failed). 0 or 1.
  int power_up(const char* program);
  /// deactivate() and close(); when the backend does not confirm the deactivation, says that
  /// the actuators may still be energised.
  void power_down(const char* program);

  [[nodiscard]] bool real() const { return real_; }
  hal::Clock& clock() { return real_ ? static_cast<hal::Clock&>(monotonic_) : virtual_; }
  hal::Backend& backend() { return *backend_; }

 private:
  bool real_;
  hal::MonotonicClock monotonic_;
  hal::VirtualClock virtual_;
  std::unique_ptr<hal::Backend> backend_;
};

}  // namespace sketchbot::tools
