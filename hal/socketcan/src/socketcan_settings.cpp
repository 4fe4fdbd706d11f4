#include "sketchbot/hal/socketcan/socketcan_settings.hpp"

namespace sketchbot::hal::socketcan {

SocketCanSettings read_socketcan_settings(config::SetupReader& setup) {
  SocketCanSettings s;
  if (config::MapReader* b = setup.backend()) {
    if (const config::Node* v = b->string("interface", s.interface, config::Need::required)) {
      mit::check_ifname(setup.reader(), *v, b->path("interface"), s.interface);
    }
  }
  s.can = mit::read_mit_settings(setup, "socketcan");
  return s;
}

}  // namespace sketchbot::hal::socketcan
