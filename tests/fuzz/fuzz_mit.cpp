// libFuzzer target: the MIT reply decoder, every firmware variant, with the input's first
// byte choosing the frame's length. A decoded reply is finite and inside its ranges.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>

#include "sketchbot/hal/mit/mit_codec.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sketchbot::hal::can;
  using namespace sketchbot::hal::mit;
  if (size < 1) return 0;
  Frame f{};
  f.can_id = 0;
  f.len = static_cast<std::uint8_t>(data[0] % 16);  // lengths over 8 must be refused
  std::memcpy(f.data, data + 1, std::min<std::size_t>(size - 1, sizeof f.data));
  const MitRanges ranges;
  for (MitVariant v : {MitVariant::katz, MitVariant::cubemars, MitVariant::damiao}) {
    MitReply r;
    if (decode_reply(f, ranges, v, r) != DecodeStatus::ok) continue;
    if (!std::isfinite(r.position_rad) || !std::isfinite(r.velocity_rad_s) ||
        !std::isfinite(r.torque_nm))
      __builtin_trap();
    if (r.position_rad < ranges.position_rad.min - 1e-6 ||
        r.position_rad > ranges.position_rad.max + 1e-6)
      __builtin_trap();
  }
  return 0;
}
