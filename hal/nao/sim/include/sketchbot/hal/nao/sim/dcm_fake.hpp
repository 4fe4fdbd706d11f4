// An in-process DCM that behaves like NAOqi's (docs/nao.md), behind the same DcmLink the real
// one is reached through.
//
//   ALMemory     a fixed set of float values: per joint Position/Actuator/Value (the last value
//                sent), Position/Sensor/Value (the plant's, after its lag), Hardness/Actuator/
//                Value, Temperature/Sensor/Status and /Value, ElectricCurrent/Sensor/Value.
//   actuators    Position and Hardness of the 25 joints, each with a time-sorted buffer of up to
//                512 timed commands. setAlias merges new commands by its update type (Merge,
//                ClearAll, ClearAfter, ClearBefore). Each 10 ms cycle consumes the commands
//                whose time has come (the newest of them is the value) and otherwise moves
//                linearly from the value sent last towards the next future command; with none
//                it holds the last value. A command stamped in the past that arrives after a
//                cycle is applied on the next cycle.
//   clock        the DCM time in int32 milliseconds, starting at start_time_ms and wrapping
//                (the default starts 5 s before the wrap, so every longer run crosses it).
//   cycle        preProcess hooks → consume/interpolate → the plant (Plant: delay and lag) →
//                sensors into ALMemory → postProcess hooks.
// Threads: on a virtual clock the DCM backend steps it (step() advances the clock one cycle);
// on the real clock start() runs it in its own thread on an absolute 10 ms timer, as the DCM's
// real-time thread. Hooks and setAlias run in that thread; connect()/disconnect() wait for it.
// Faults: a joint's temperature status from a cycle on; a DCM that stops cycling (freeze).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <functional>
#include <mutex>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/hal/clock.hpp"
#include "sketchbot/hal/nao/buttons.hpp"
#include "sketchbot/hal/nao/dcm_link.hpp"
#include "sketchbot/hal/nao/joints.hpp"
#include "sketchbot/hal/nao/sim/plant.hpp"

namespace sketchbot::hal::nao::sim {

struct DcmFakeOptions {
  PlantOptions plant = PlantOptions::nao();
  std::int32_t start_time_ms = 2'147'483'647 - 5'000;
  std::int64_t cycle_ns = 10'000'000;
  std::size_t buffer_depth = 512;           ///< timed commands per actuator (NAOqi 2.x)
  int temperature_joint = -1;               ///< NAO index of a joint whose status is set...
  int temperature_status = 0;               ///< ...to this...
  std::int64_t temperature_from_cycle = 0;  ///< ...from this cycle on
  std::int64_t freeze_from_cycle = -1;      ///< the DCM stops cycling (hooks too) from here
  /// The buttons' presses, in seconds from the first cycle (backend.dcm.fake.presses).
  std::vector<ButtonPress> presses;
};

class DcmFake final : public DcmLink {
 public:
  /// `clock` must outlive the fake: a virtual clock makes it stepped, a real one threaded.
  DcmFake(DcmFakeOptions o, Clock& clock);
  ~DcmFake() override;

  Result<int> create_alias(const std::string& name, const std::vector<std::string>& keys) override;
  Result<std::vector<const float*>> sensor_pointers(const std::vector<std::string>& keys) override;
  Result<> connect(std::function<void()> pre, std::function<void()> post) override;
  void disconnect() noexcept override;
  std::int32_t time_ms(std::int32_t offset_ms) noexcept override;
  bool set_alias(const AliasCommand& c) noexcept override;
  [[nodiscard]] std::int64_t cycle_ns() const noexcept override { return o_.cycle_ns; }
  [[nodiscard]] bool stepped() const noexcept override { return clock_.is_virtual(); }
  /// One DCM cycle (virtual clock: the clock advances one cycle first).
  void step() noexcept override;

  // For tests (not real-time safe where they allocate):
  /// ALMemory's value of a key; NaN when the key is unknown.
  [[nodiscard]] float memory(const std::string& key) const;
  /// Timed commands buffered for an actuator key (e.g. "RElbowRoll/Position/Actuator/Value").
  [[nodiscard]] std::size_t buffered(const std::string& actuator) const;
  [[nodiscard]] std::uint64_t cycles() const noexcept { return cycles_.load(); }
  [[nodiscard]] std::uint64_t overflows() const noexcept { return overflows_; }
  /// Every set_alias call so far, for tests of what a backend sends.
  struct Sent {
    int alias;
    UpdateType update;
    std::vector<std::int32_t> times;
    std::vector<float> values;
  };
  void record_sends(bool on) { record_ = on; }
  [[nodiscard]] std::vector<Sent> sends() const;
  [[nodiscard]] Plant& plant() noexcept { return plant_; }

 private:
  struct Timed {
    std::int32_t t;
    float v;
  };
  struct Actuator {
    std::vector<Timed> buf;  // sorted by time (wrap-aware), capacity fixed at construction
    float value = 0;         // the value sent last
    std::int32_t value_t = 0;
    int memory = -1;  // its Position/Actuator/Value or Hardness/Actuator/Value slot
  };
  int memory_slot(const std::string& key) const;
  int actuator_slot(const std::string& key) const;
  void insert(Actuator& a, std::int32_t t, float v) noexcept;
  void cycle() noexcept;
  void run_thread();

  DcmFakeOptions o_;
  Clock& clock_;
  Plant plant_;
  std::int64_t epoch_ns_ = 0;
  std::vector<std::string> memory_keys_;
  std::vector<float> memory_;
  std::size_t button_slot_ = 0;      // kNaoButtons' keys in memory_ from here
  std::vector<Actuator> actuators_;  // 0..24 Position, 25..49 Hardness
  std::vector<std::vector<int>> aliases_;
  std::function<void()> pre_, post_;
  std::atomic<bool> connected_{false}, running_{false};
  std::thread thread_;
  mutable std::mutex sends_mutex_;  // tests only: guards sends_
  bool record_ = false;
  std::vector<Sent> sends_;
  std::atomic<std::uint64_t> cycles_{0};
  std::uint64_t overflows_ = 0;
};

}  // namespace sketchbot::hal::nao::sim
