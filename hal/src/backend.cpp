#include "sketchbot/hal/backend.hpp"

namespace sketchbot::hal {

std::string_view to_string(Status s) noexcept {
  switch (s) {
    case Status::ok:
      return "ok";
    case Status::degraded:
      return "degraded";
    case Status::fault:
      return "fault";
  }
  return "?";
}

const char* clock_misfit(Pacing p, bool virtual_clock) noexcept {
  if (p == Pacing::lockstep && !virtual_clock)
    return "a lock-step backend (the loopback backend on the in-process bus) needs the virtual "
           "clock";
  if (p == Pacing::sleep && virtual_clock)
    return "a backend paced by the loop's timer needs the real clock (the virtual clock is for "
           "the loopback backend on the in-process bus, or the mock)";
  return nullptr;
}

std::string_view to_string(Pacing p) noexcept {
  switch (p) {
    case Pacing::sleep:
      return "sleep";
    case Pacing::lockstep:
      return "lockstep";
    case Pacing::hardware:
      return "hardware";
  }
  return "?";
}

}  // namespace sketchbot::hal
