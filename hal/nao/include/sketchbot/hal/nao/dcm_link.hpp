// What the DCM backend needs of NAOqi's DCM (NAO V4/V5), and nothing more: aliases, timed
// commands, the DCM's clock, fast sensor pointers and the two cycle hooks. Two links exist:
//   naoqi/   the real DCM, from inside NAOqi (built only with the NAOqi C++ SDK)
//   sim/     DcmFake, an in-process DCM that behaves like the real one (tests, sketchd)
// The DCM's semantics (docs/nao.md): each actuator has a buffer of timed commands; each 10 ms
// cycle it consumes those whose time has come and interpolates linearly towards the next
// future one, or holds the last value. Time is the DCM's int32 milliseconds, which wrap.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "sketchbot/core/result.hpp"

namespace sketchbot::hal::nao {

/// How a new timed command meets the ones already buffered for an actuator.
enum class UpdateType : std::uint8_t {
  merge,         ///< added to the buffer
  clear_all,     ///< the buffer is emptied first
  clear_after,   ///< buffered commands later than the earliest new one are dropped
  clear_before,  ///< buffered commands earlier than the latest new one are dropped
};
const char* to_string(UpdateType u) noexcept;

/// One setAlias in the "time-separate" layout: T times, and for each actuator of the alias
/// exactly T values (values[a * T + t]). Importance is always 0 (the DCM ignores it).
struct AliasCommand {
  int alias = -1;  ///< as create_alias returned it
  UpdateType update = UpdateType::clear_all;
  const std::int32_t* times_ms = nullptr;
  std::size_t time_count = 0;
  const float* values = nullptr;
  std::size_t actuator_count = 0;
};

/// The signed difference a − b of two DCM times, correct across the int32 wrap.
constexpr std::int32_t dcm_time_diff(std::int32_t a, std::int32_t b) noexcept {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(a) - static_cast<std::uint32_t>(b));
}

class DcmLink {
 public:
  virtual ~DcmLink() = default;

  // Start-up (may allocate, may fail):
  /// createAlias: a named list of actuator keys; returns its handle. Unknown keys fail.
  virtual Result<int> create_alias(const std::string& name,
                                   const std::vector<std::string>& keys) = 0;
  /// Where ALMemory keeps each key's value (getDataPtr): pointers the DCM updates in place.
  virtual Result<std::vector<const float*>> sensor_pointers(
      const std::vector<std::string>& keys) = 0;
  /// Registers the hooks, called in the DCM's real-time thread every cycle: `pre` right after
  /// the DCM wakes (before it computes the orders), `post` once the sensors are in ALMemory.
  virtual Result<> connect(std::function<void()> pre, std::function<void()> post) = 0;
  /// Removes the hooks; when it returns, neither is running or will run again.
  virtual void disconnect() noexcept = 0;

  // In the hooks (real-time safe):
  /// The DCM's time now plus `offset_ms` (getTime).
  virtual std::int32_t time_ms(std::int32_t offset_ms) noexcept = 0;
  /// setAlias. False when the command is malformed (wrong alias, count or layout).
  virtual bool set_alias(const AliasCommand& c) noexcept = 0;

  /// The DCM's cycle time in ns (10 ms on NAO).
  [[nodiscard]] virtual std::int64_t cycle_ns() const noexcept = 0;
  /// True when the backend must run the cycle itself (a fake on a virtual clock): then
  /// step() runs one whole DCM cycle in the caller's thread. Otherwise the DCM runs on its own.
  [[nodiscard]] virtual bool stepped() const noexcept { return false; }
  virtual void step() noexcept {}
};

/// The real DCM of this process, when it runs inside NAOqi: the sketchbot NAOqi module
/// (naoqi/) registers its link before it starts a session, and the factory's `link: naoqi`
/// uses it. Null everywhere else. Start-up code.
void register_process_dcm_link(DcmLink* link) noexcept;
DcmLink* process_dcm_link() noexcept;

}  // namespace sketchbot::hal::nao
