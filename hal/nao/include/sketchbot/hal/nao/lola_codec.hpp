// LoLA's two messages (NAO V6, NAOqi 2.8 RoboCup image; docs/nao.md), packed into and parsed
// from caller-owned buffers without allocation.
//
//   sensors    LoLA → client, one msgpack map of 13 keys every 12 ms, exactly 896 bytes
//   actuators  client → LoLA, one map; the full map of 11 keys is 786 bytes. LoLA (and
//              sketch-lola-sim) read the client's bytes as a stream: a reply may be split
//              into several maps, or arrive in pieces, and the last value of a key wins.
// Parsing goes by key, never by position, and skips keys it does not know.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "sketchbot/hal/nao/joints.hpp"
#include "sketchbot/hal/nao/msgpack.hpp"

namespace sketchbot::hal::nao {

inline constexpr std::size_t kLolaSensorPacketSize = 896;
inline constexpr std::size_t kLolaActuatorPacketSize = 786;
inline constexpr std::int64_t kLolaCycleNs = 12'000'000;

/// Sensor keys, as bits of LolaSensors::present.
enum class SensorKey : std::uint8_t {
  stiffness,
  position,
  temperature,
  current,
  battery,
  accelerometer,
  gyroscope,
  angles,
  sonar,
  fsr,
  touch,
  status,
  robot_config,
  count
};
const char* key_name(SensorKey k) noexcept;

struct LolaSensors {
  std::array<float, kJointCount> position{};       ///< rad, joints.hpp order
  std::array<float, kJointCount> stiffness{};      ///< 0..1 as applied
  std::array<float, kJointCount> temperature{};    ///< °C
  std::array<float, kJointCount> current{};        ///< A
  std::array<std::uint8_t, kJointCount> status{};  ///< TemperatureStatus 0..3
  std::array<float, 4> battery{};  ///< charge 0..1, status bits, current A, temperature
  std::array<float, 3> accelerometer{};
  std::array<float, 3> gyroscope{};
  std::array<float, 2> angles{};
  std::array<float, 2> sonar{};
  std::array<float, 8> fsr{};
  std::array<float, 14> touch{};
  /// Body id, body version, head id, head version; NUL-terminated.
  std::array<std::array<char, 24>, 4> robot_config{};
  std::uint32_t present = 0;  ///< bit k: SensorKey k was in the packet

  [[nodiscard]] bool has(SensorKey k) const noexcept {
    return (present >> static_cast<unsigned>(k)) & 1u;
  }
};

/// Where and why a parse failed: the byte offset, and the key being read (null when none).
struct ParseError {
  msgpack::Error error = msgpack::Error::none;
  std::size_t offset = 0;
  const char* key = nullptr;
  explicit operator bool() const noexcept { return error != msgpack::Error::none; }
};

/// Packs a full sensor map the way LoLA does: 13 keys, float32 values, Status as positive
/// fixint, RobotConfig strings as given. Returns the size (896 with 20/5/20/5-character
/// RobotConfig strings and every Status below 128), or 0 when `out` is too small.
std::size_t pack_sensors(const LolaSensors& s, std::uint8_t* out, std::size_t capacity) noexcept;

/// Parses one sensor map that must fill `data` exactly. The joint keys Position, Stiffness,
/// Temperature, Current and Status are required, each with 25 values; the others are taken
/// when present (with their lengths checked) and unknown keys are skipped. Status may be an
/// int or a float (sources disagree). On an error `out` is partly written.
ParseError parse_sensors(const std::uint8_t* data, std::size_t size, LolaSensors& out) noexcept;

/// Actuator keys, as bits of LolaActuators::present.
enum class ActuatorKey : std::uint8_t {
  position,
  stiffness,
  chest,
  l_ear,
  l_eye,
  l_foot,
  r_ear,
  r_eye,
  r_foot,
  skull,
  sonar,
  count
};
const char* key_name(ActuatorKey k) noexcept;

struct LolaActuators {
  std::array<float, kJointCount> position{};   ///< rad
  std::array<float, kJointCount> stiffness{};  ///< 0..1
  std::array<float, 3> chest{}, l_foot{}, r_foot{};
  std::array<float, 10> l_ear{}, r_ear{};
  std::array<float, 24> l_eye{}, r_eye{};
  std::array<float, 12> skull{};
  std::array<bool, 2> sonar{};
  std::uint32_t present = 0;  ///< bit k: ActuatorKey k was received

  [[nodiscard]] bool has(ActuatorKey k) const noexcept {
    return (present >> static_cast<unsigned>(k)) & 1u;
  }
};

/// Packs the full actuator map (all 11 keys, LEDs off unless set, sonar as given): 786 bytes.
/// Returns the size, or 0 when `out` is too small.
std::size_t pack_actuators(const LolaActuators& a, std::uint8_t* out,
                           std::size_t capacity) noexcept;

/// Reads the first complete actuator map at the start of `data` and merges its keys into `out`
/// (the last value wins; `present` gains their bits). `consumed` is the map's length.
/// Error::truncated means the map is not complete yet: wait for more bytes. Any other error
/// is a broken stream. Keys of known names with a wrong length are errors; unknown keys are
/// skipped.
ParseError parse_actuators(const std::uint8_t* data, std::size_t size, LolaActuators& out,
                           std::size_t& consumed) noexcept;

}  // namespace sketchbot::hal::nao
