// The robot's own button (a NAO's front head sensor or its chest button), read in the hard
// loop: debounced, a short press toggles the pause (pause, and go on from a pause or a pen
// change), a long one is the controlled stop. Real-time safe: no allocation, no I/O.
#pragma once

#include <cstdint>

namespace sketchbot::rt {

class RobotButton {
 public:
  /// A change of the raw input counts once it has lasted this long.
  static constexpr double kDebounceS = 0.03;
  /// Held this long: a long press (the stop), said while it is still held.
  static constexpr double kLongPressS = 2.0;

  enum class Event : std::uint8_t { none = 0, press = 1, long_press = 2 };

  /// One cycle of `dt` seconds with the raw input `down`. A press is said when the button
  /// comes up before kLongPressS; a long press once, when it has been held that long (its
  /// release then says nothing).
  Event update(bool down, double dt) noexcept {
    Event e = Event::none;
    if (down != stable_) {
      changing_s_ += dt;
      if (changing_s_ + 1e-9 >= kDebounceS) {
        stable_ = down;
        changing_s_ = 0;
        if (stable_) {
          held_s_ = 0;
          long_said_ = false;
        } else if (!long_said_) {
          e = Event::press;
        }
      }
    } else {
      changing_s_ = 0;
    }
    if (stable_ && !long_said_) {
      held_s_ += dt;
      if (held_s_ + 1e-9 >= kLongPressS) {
        long_said_ = true;
        e = Event::long_press;
      }
    }
    return e;
  }
  [[nodiscard]] bool down() const noexcept { return stable_; }

 private:
  bool stable_ = false;
  bool long_said_ = false;
  double changing_s_ = 0, held_s_ = 0;
};

}  // namespace sketchbot::rt
