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
