#include "sketchbot/hal/nao/lola_codec.hpp"

#include <cmath>
#include <cstring>
#include <string_view>

namespace sketchbot::hal::nao {
namespace {

constexpr std::array<const char*, static_cast<std::size_t>(SensorKey::count)> kSensorKeys = {
    "Stiffness", "Position", "Temperature", "Current", "Battery", "Accelerometer", "Gyroscope",
    "Angles",    "Sonar",    "FSR",         "Touch",   "Status",  "RobotConfig"};

constexpr std::array<const char*, static_cast<std::size_t>(ActuatorKey::count)> kActuatorKeys = {
    "Position", "Stiffness", "Chest", "LEar",  "LEye", "LFoot",
    "REar",     "REye",      "RFoot", "Skull", "Sonar"};

template <std::size_t N>
int find_key(const std::array<const char*, N>& names, std::string_view k) noexcept {
  for (std::size_t i = 0; i < N; ++i) {
    if (k == names[i]) return static_cast<int>(i);
  }
  return -1;
}

ParseError error_at(const msgpack::Reader& r, const char* key) noexcept {
  return {r.error(), r.offset(), key};
}

// An array of exactly N finite numbers into `out`.
template <class T, std::size_t N>
bool read_numbers(msgpack::Reader& r, std::array<T, N>& out) noexcept {
  std::uint32_t n = 0;
  if (!r.array(n)) return false;
  if (n != N) return r.fail(msgpack::Error::bad_length);
  for (std::size_t i = 0; i < N; ++i) {
    double v = 0;
    if (!r.number(v)) return false;
    if (!std::isfinite(v)) return r.fail(msgpack::Error::not_finite);
    out[i] = static_cast<T>(v);
  }
  return true;
}

bool read_status(msgpack::Reader& r, std::array<std::uint8_t, kJointCount>& out) noexcept {
  std::uint32_t n = 0;
  if (!r.array(n)) return false;
  if (n != kJointCount) return r.fail(msgpack::Error::bad_length);
  for (std::size_t i = 0; i < kJointCount; ++i) {
    double v = 0;
    if (!r.number(v)) return false;
    if (!(v >= 0 && v <= 255)) return r.fail(msgpack::Error::bad_type);
    out[i] = static_cast<std::uint8_t>(v);
  }
  return true;
}

bool read_bools(msgpack::Reader& r, std::array<bool, 2>& out) noexcept {
  std::uint32_t n = 0;
  if (!r.array(n)) return false;
  if (n != out.size()) return r.fail(msgpack::Error::bad_length);
  for (bool& b : out) {
    if (!r.boolean(b)) return false;
  }
  return true;
}

bool read_strings(msgpack::Reader& r, std::array<std::array<char, 24>, 4>& out) noexcept {
  std::uint32_t n = 0;
  if (!r.array(n)) return false;
  if (n != out.size()) return r.fail(msgpack::Error::bad_length);
  for (auto& dst : out) {
    std::string_view s;
    if (!r.str(s)) return false;
    const std::size_t len = s.size() < dst.size() - 1 ? s.size() : dst.size() - 1;
    std::memcpy(dst.data(), s.data(), len);
    dst[len] = '\0';
  }
  return true;
}

}  // namespace

const char* key_name(SensorKey k) noexcept {
  const auto i = static_cast<std::size_t>(k);
  return i < kSensorKeys.size() ? kSensorKeys[i] : "?";
}

const char* key_name(ActuatorKey k) noexcept {
  const auto i = static_cast<std::size_t>(k);
  return i < kActuatorKeys.size() ? kActuatorKeys[i] : "?";
}

std::size_t pack_sensors(const LolaSensors& s, std::uint8_t* out, std::size_t capacity) noexcept {
  msgpack::Writer w(out, capacity);
  w.map(13);
  // LoLA's own key order on the robot (NaoTH's LolaData.h, Nao Devils): alphabetical.
  w.str("RobotConfig");
  w.array(4);
  for (const auto& c : s.robot_config)
    w.str(std::string_view(c.data(), ::strnlen(c.data(), c.size())));
  w.float_array("Accelerometer", s.accelerometer.data(), s.accelerometer.size());
  w.float_array("Angles", s.angles.data(), s.angles.size());
  w.float_array("Battery", s.battery.data(), s.battery.size());
  w.float_array("Current", s.current.data(), kJointCount);
  w.float_array("FSR", s.fsr.data(), s.fsr.size());
  w.float_array("Gyroscope", s.gyroscope.data(), s.gyroscope.size());
  w.float_array("Position", s.position.data(), kJointCount);
  w.float_array("Sonar", s.sonar.data(), s.sonar.size());
  w.float_array("Stiffness", s.stiffness.data(), kJointCount);
  w.float_array("Temperature", s.temperature.data(), kJointCount);
  w.float_array("Touch", s.touch.data(), s.touch.size());
  w.str("Status");
  w.array(kJointCount);
  for (std::uint8_t v : s.status) w.uint(v);
  return w.ok() ? w.size() : 0;
}

ParseError parse_sensors(const std::uint8_t* data, std::size_t size, LolaSensors& out) noexcept {
  msgpack::Reader r(data, size);
  out.present = 0;
  std::uint32_t n = 0;
  if (!r.map(n)) return error_at(r, nullptr);
  for (std::uint32_t e = 0; e < n; ++e) {
    std::string_view k;
    if (!r.str(k)) return error_at(r, nullptr);
    const int idx = find_key(kSensorKeys, k);
    if (idx < 0) {
      if (!r.skip()) return error_at(r, nullptr);
      continue;
    }
    const auto key = static_cast<SensorKey>(idx);
    bool ok = false;
    switch (key) {
      case SensorKey::stiffness:
        ok = read_numbers(r, out.stiffness);
        break;
      case SensorKey::position:
        ok = read_numbers(r, out.position);
        break;
      case SensorKey::temperature:
        ok = read_numbers(r, out.temperature);
        break;
      case SensorKey::current:
        ok = read_numbers(r, out.current);
        break;
      case SensorKey::battery:
        ok = read_numbers(r, out.battery);
        break;
      case SensorKey::accelerometer:
        ok = read_numbers(r, out.accelerometer);
        break;
      case SensorKey::gyroscope:
        ok = read_numbers(r, out.gyroscope);
        break;
      case SensorKey::angles:
        ok = read_numbers(r, out.angles);
        break;
      case SensorKey::sonar:
        ok = read_numbers(r, out.sonar);
        break;
      case SensorKey::fsr:
        ok = read_numbers(r, out.fsr);
        break;
      case SensorKey::touch:
        ok = read_numbers(r, out.touch);
        break;
      case SensorKey::status:
        ok = read_status(r, out.status);
        break;
      case SensorKey::robot_config:
        ok = read_strings(r, out.robot_config);
        break;
      case SensorKey::count:
        break;
    }
    if (!ok) return error_at(r, key_name(key));
    out.present |= 1u << idx;
  }
  if (!r.at_end()) {
    r.fail(msgpack::Error::trailing_bytes);
    return error_at(r, nullptr);
  }
  for (SensorKey k : {SensorKey::position, SensorKey::stiffness, SensorKey::temperature,
                      SensorKey::current, SensorKey::status}) {
    if (!out.has(k)) {
      r.fail(msgpack::Error::missing_key);
      return error_at(r, key_name(k));
    }
  }
  return {};
}

std::size_t pack_actuators(const LolaActuators& a, std::uint8_t* out,
                           std::size_t capacity) noexcept {
  msgpack::Writer w(out, capacity);
  w.map(11);
  w.float_array("Position", a.position.data(), kJointCount);
  w.float_array("Stiffness", a.stiffness.data(), kJointCount);
  w.float_array("Chest", a.chest.data(), a.chest.size());
  w.float_array("LEar", a.l_ear.data(), a.l_ear.size());
  w.float_array("LEye", a.l_eye.data(), a.l_eye.size());
  w.float_array("LFoot", a.l_foot.data(), a.l_foot.size());
  w.float_array("REar", a.r_ear.data(), a.r_ear.size());
  w.float_array("REye", a.r_eye.data(), a.r_eye.size());
  w.float_array("RFoot", a.r_foot.data(), a.r_foot.size());
  w.float_array("Skull", a.skull.data(), a.skull.size());
  w.str("Sonar");
  w.array(2);
  w.boolean(a.sonar[0]);
  w.boolean(a.sonar[1]);
  return w.ok() ? w.size() : 0;
}

ParseError parse_actuators(const std::uint8_t* data, std::size_t size, LolaActuators& out,
                           std::size_t& consumed) noexcept {
  // Parse into a copy so that a map still arriving changes nothing (it is read again whole).
  LolaActuators next = out;
  msgpack::Reader r(data, size);
  consumed = 0;
  std::uint32_t n = 0;
  if (!r.map(n)) return error_at(r, nullptr);
  for (std::uint32_t e = 0; e < n; ++e) {
    std::string_view k;
    if (!r.str(k)) return error_at(r, nullptr);
    const int idx = find_key(kActuatorKeys, k);
    if (idx < 0) {
      if (!r.skip()) return error_at(r, nullptr);
      continue;
    }
    const auto key = static_cast<ActuatorKey>(idx);
    bool ok = false;
    switch (key) {
      case ActuatorKey::position:
        ok = read_numbers(r, next.position);
        break;
      case ActuatorKey::stiffness:
        ok = read_numbers(r, next.stiffness);
        break;
      case ActuatorKey::chest:
        ok = read_numbers(r, next.chest);
        break;
      case ActuatorKey::l_ear:
        ok = read_numbers(r, next.l_ear);
        break;
      case ActuatorKey::l_eye:
        ok = read_numbers(r, next.l_eye);
        break;
      case ActuatorKey::l_foot:
        ok = read_numbers(r, next.l_foot);
        break;
      case ActuatorKey::r_ear:
        ok = read_numbers(r, next.r_ear);
        break;
      case ActuatorKey::r_eye:
        ok = read_numbers(r, next.r_eye);
        break;
      case ActuatorKey::r_foot:
        ok = read_numbers(r, next.r_foot);
        break;
      case ActuatorKey::skull:
        ok = read_numbers(r, next.skull);
        break;
      case ActuatorKey::sonar:
        ok = read_bools(r, next.sonar);
        break;
      case ActuatorKey::count:
        break;
    }
    if (!ok) return error_at(r, key_name(key));
    next.present |= 1u << idx;
  }
  out = next;
  consumed = r.offset();
  return {};
}

}  // namespace sketchbot::hal::nao
