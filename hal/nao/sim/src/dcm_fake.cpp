#include "sketchbot/hal/nao/sim/dcm_fake.hpp"

#include <cerrno>
#include <cmath>
#include <ctime>
#include <limits>

namespace sketchbot::hal::nao::sim {
namespace {

constexpr std::array<const char*, 6> kMemoryKinds = {
    "Position/Actuator/Value",   "Hardness/Actuator/Value",  "Position/Sensor/Value",
    "Temperature/Sensor/Status", "Temperature/Sensor/Value", "ElectricCurrent/Sensor/Value"};
enum Kind : std::size_t { kPosAct, kHardAct, kPosSens, kTempStatus, kTempValue, kCurrent };

// Accepts the short key "J/..." and the long "Device/SubDeviceList/J/...".
std::string short_key(const std::string& key) {
  constexpr std::string_view prefix = "Device/SubDeviceList/";
  return key.rfind(prefix, 0) == 0 ? key.substr(prefix.size()) : key;
}

}  // namespace

DcmFake::DcmFake(DcmFakeOptions o, Clock& clock)
    : o_(std::move(o)), clock_(clock), plant_(o_.plant) {
  epoch_ns_ = clock_.now_ns();
  for (std::string_view j : kJointNames) {
    for (const char* k : kMemoryKinds) memory_keys_.push_back(std::string(j) + "/" + k);
  }
  button_slot_ = memory_keys_.size();
  for (const NaoButton& b : kNaoButtons) memory_keys_.push_back(b.dcm_key);
  memory_.assign(memory_keys_.size(), 0.0f);
  actuators_.resize(2 * kJointCount);
  for (std::size_t j = 0; j < kJointCount; ++j) {
    for (std::size_t kind = 0; kind < 2; ++kind) {
      Actuator& a = actuators_[kind * kJointCount + j];
      a.buf.reserve(o_.buffer_depth);
      a.memory = static_cast<int>(j * kMemoryKinds.size() + (kind == 0 ? kPosAct : kHardAct));
      a.value = kind == 0 ? static_cast<float>(o_.plant.initial_rad[j]) : 0.0f;
      a.value_t = o_.start_time_ms;
      memory_[static_cast<std::size_t>(a.memory)] = a.value;
    }
    memory_[j * kMemoryKinds.size() + kPosSens] = plant_.measured(j);
    memory_[j * kMemoryKinds.size() + kTempValue] = 30.0f;
  }
}

DcmFake::~DcmFake() {
  disconnect();
}

int DcmFake::memory_slot(const std::string& key) const {
  const std::string k = short_key(key);
  for (std::size_t i = 0; i < memory_keys_.size(); ++i) {
    if (memory_keys_[i] == k) return static_cast<int>(i);
  }
  return -1;
}

int DcmFake::actuator_slot(const std::string& key) const {
  const int m = memory_slot(key);
  for (std::size_t i = 0; i < actuators_.size(); ++i) {
    if (actuators_[i].memory == m && m >= 0) return static_cast<int>(i);
  }
  return -1;
}

Result<int> DcmFake::create_alias(const std::string& name, const std::vector<std::string>& keys) {
  if (connected_.load()) return fail("createAlias while the DCM cycle runs (not thread-safe)");
  std::vector<int> members;
  std::string unknown;
  for (const std::string& k : keys) {
    const int a = actuator_slot(k);
    if (a < 0) unknown += (unknown.empty() ? "" : ", ") + k;
    members.push_back(a);
  }
  if (!unknown.empty()) return fail("alias " + name + ": unknown actuator keys: " + unknown);
  if (members.empty()) return fail("alias " + name + ": no keys");
  aliases_.push_back(std::move(members));
  return static_cast<int>(aliases_.size() - 1);
}

Result<std::vector<const float*>> DcmFake::sensor_pointers(const std::vector<std::string>& keys) {
  std::vector<const float*> out;
  for (const std::string& k : keys) {
    const int m = memory_slot(k);
    if (m < 0) return fail("ALMemory has no key " + k);
    out.push_back(&memory_[static_cast<std::size_t>(m)]);
  }
  return out;
}

Result<> DcmFake::connect(std::function<void()> pre, std::function<void()> post) {
  if (connected_.load()) return fail("the DCM hooks are already connected");
  pre_ = std::move(pre);
  post_ = std::move(post);
  connected_.store(true);
  if (!stepped()) {
    running_.store(true);
    thread_ = std::thread([this] { run_thread(); });
  }
  return ok();
}

void DcmFake::disconnect() noexcept {
  running_.store(false);
  if (thread_.joinable()) thread_.join();
  connected_.store(false);
  pre_ = nullptr;
  post_ = nullptr;
}

std::int32_t DcmFake::time_ms(std::int32_t offset_ms) noexcept {
  const std::int64_t elapsed_ms = (clock_.now_ns() - epoch_ns_) / 1'000'000;
  const auto t = static_cast<std::uint32_t>(o_.start_time_ms) +
                 static_cast<std::uint32_t>(elapsed_ms) + static_cast<std::uint32_t>(offset_ms);
  return static_cast<std::int32_t>(t);
}

void DcmFake::insert(Actuator& a, std::int32_t t, float v) noexcept {
  if (a.buf.size() >= o_.buffer_depth) {
    ++overflows_;  // the DCM's buffer is full: the command is lost
    return;
  }
  // After every command at the same time or earlier (wrap-aware).
  auto it = a.buf.begin();
  while (it != a.buf.end() && dcm_time_diff(it->t, t) <= 0) ++it;
  a.buf.insert(it, Timed{t, v});  // within the reserved capacity: no allocation
}

bool DcmFake::set_alias(const AliasCommand& c) noexcept {
  if (c.alias < 0 || static_cast<std::size_t>(c.alias) >= aliases_.size()) return false;
  const std::vector<int>& members = aliases_[static_cast<std::size_t>(c.alias)];
  if (c.actuator_count != members.size() || c.time_count == 0 || c.times_ms == nullptr ||
      c.values == nullptr) {
    return false;
  }
  for (std::size_t i = 0; i < c.actuator_count * c.time_count; ++i) {
    if (!std::isfinite(c.values[i])) return false;
  }
  std::int32_t first = c.times_ms[0], last = c.times_ms[0];
  for (std::size_t t = 1; t < c.time_count; ++t) {
    if (dcm_time_diff(c.times_ms[t], first) < 0) first = c.times_ms[t];
    if (dcm_time_diff(c.times_ms[t], last) > 0) last = c.times_ms[t];
  }
  for (std::size_t m = 0; m < members.size(); ++m) {
    Actuator& a = actuators_[static_cast<std::size_t>(members[m])];
    switch (c.update) {
      case UpdateType::merge:
        break;
      case UpdateType::clear_all:
        a.buf.clear();
        break;
      case UpdateType::clear_after:
        while (!a.buf.empty() && dcm_time_diff(a.buf.back().t, first) > 0) a.buf.pop_back();
        break;
      case UpdateType::clear_before: {
        std::size_t k = 0;
        while (k < a.buf.size() && dcm_time_diff(a.buf[k].t, last) < 0) ++k;
        a.buf.erase(a.buf.begin(), a.buf.begin() + static_cast<std::ptrdiff_t>(k));
        break;
      }
    }
    for (std::size_t t = 0; t < c.time_count; ++t) {
      insert(a, c.times_ms[t], c.values[m * c.time_count + t]);
    }
  }
  if (record_) {
    std::lock_guard<std::mutex> lock(sends_mutex_);
    sends_.push_back({c.alias, c.update,
                      std::vector<std::int32_t>(c.times_ms, c.times_ms + c.time_count),
                      std::vector<float>(c.values, c.values + c.actuator_count * c.time_count)});
  }
  return true;
}

void DcmFake::cycle() noexcept {
  const auto n = static_cast<std::int64_t>(cycles_.load(std::memory_order_relaxed));
  if (o_.freeze_from_cycle >= 0 && n >= o_.freeze_from_cycle) return;
  if (pre_) pre_();
  const std::int32_t now = time_ms(0);
  for (Actuator& a : actuators_) {
    bool consumed = false;
    std::size_t k = 0;
    while (k < a.buf.size() && dcm_time_diff(a.buf[k].t, now) <= 0) {
      a.value = a.buf[k].v;
      consumed = true;
      ++k;
    }
    a.buf.erase(a.buf.begin(), a.buf.begin() + static_cast<std::ptrdiff_t>(k));
    if (!consumed && !a.buf.empty()) {
      // Linear from the value sent last towards the next command.
      const Timed& next = a.buf.front();
      const std::int32_t span = dcm_time_diff(next.t, a.value_t);
      const std::int32_t done = dcm_time_diff(now, a.value_t);
      if (span > 0 && done > 0) {
        a.value += (next.v - a.value) * static_cast<float>(done) / static_cast<float>(span);
      }
    }
    a.value_t = now;
    memory_[static_cast<std::size_t>(a.memory)] = a.value;
  }
  std::array<float, kJointCount> position{}, hardness{};
  for (std::size_t j = 0; j < kJointCount; ++j) {
    position[j] = actuators_[j].value;
    hardness[j] = actuators_[kJointCount + j].value;
  }
  if (o_.temperature_joint >= 0 && n >= o_.temperature_from_cycle) {
    plant_.status[static_cast<std::size_t>(o_.temperature_joint)] =
        static_cast<std::uint8_t>(o_.temperature_status);
  }
  plant_.command(position, hardness);
  plant_.step(static_cast<double>(o_.cycle_ns) * 1e-9);
  for (std::size_t j = 0; j < kJointCount; ++j) {
    float* m = &memory_[j * kMemoryKinds.size()];
    m[kPosSens] = plant_.measured(j);
    m[kTempStatus] = static_cast<float>(plant_.temperature_status(j));
    m[kTempValue] = static_cast<float>(plant_.temperature_c(j));
    m[kCurrent] = static_cast<float>(plant_.current_a(j));
  }
  const std::uint8_t down =
      pressed_at(o_.presses, static_cast<double>(n) * static_cast<double>(o_.cycle_ns) * 1e-9);
  for (std::size_t b = 0; b < kNaoButtons.size(); ++b)
    memory_[button_slot_ + b] = (down & kNaoButtons[b].bit) != 0 ? 1.0f : 0.0f;
  cycles_.fetch_add(1, std::memory_order_relaxed);
  if (post_) post_();
}

void DcmFake::step() noexcept {
  clock_.sleep_until_ns(clock_.now_ns() + o_.cycle_ns);
  if (o_.freeze_from_cycle >= 0 &&
      static_cast<std::int64_t>(cycles_.load()) >= o_.freeze_from_cycle) {
    return;
  }
  cycle();
}

void DcmFake::run_thread() {
  timespec now{};
  clock_gettime(CLOCK_MONOTONIC, &now);
  std::int64_t next_ns = static_cast<std::int64_t>(now.tv_sec) * 1'000'000'000 + now.tv_nsec;
  while (running_.load(std::memory_order_relaxed)) {
    next_ns += o_.cycle_ns;
    const timespec next{static_cast<time_t>(next_ns / 1'000'000'000),
                        static_cast<long>(next_ns % 1'000'000'000)};
    while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &next, nullptr) == EINTR) {
    }
    cycle();
  }
}

float DcmFake::memory(const std::string& key) const {
  const int m = memory_slot(key);
  return m < 0 ? std::numeric_limits<float>::quiet_NaN() : memory_[static_cast<std::size_t>(m)];
}

std::size_t DcmFake::buffered(const std::string& actuator) const {
  const int a = actuator_slot(actuator);
  return a < 0 ? 0 : actuators_[static_cast<std::size_t>(a)].buf.size();
}

std::vector<DcmFake::Sent> DcmFake::sends() const {
  std::lock_guard<std::mutex> lock(sends_mutex_);
  return sends_;
}

}  // namespace sketchbot::hal::nao::sim
