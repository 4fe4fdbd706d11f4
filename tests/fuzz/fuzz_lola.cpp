// libFuzzer target: the LoLA codec both ways: the sensor packet parser (robot side) and the
// actuator stream parser (simulator side), fed the input as a stream in pieces.
#include <cstddef>
#include <cstdint>

#include "sketchbot/hal/nao/lola_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sketchbot::hal::nao;
  LolaSensors s;
  const ParseError e = parse_sensors(data, size, s);
  if (e && e.offset > size) __builtin_trap();
  // The stream: maps one after the other until an error or the end.
  LolaActuators a;
  std::size_t at = 0;
  while (at < size) {
    std::size_t used = 0;
    const ParseError pe = parse_actuators(data + at, size - at, a, used);
    if (pe) break;
    if (used == 0 || used > size - at) __builtin_trap();
    at += used;
  }
  return 0;
}
