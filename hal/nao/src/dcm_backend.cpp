#include "sketchbot/hal/nao/dcm_backend.hpp"

#include "sketchbot/hal/nao/buttons.hpp"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <ctime>

#include "sketchbot/core/rt_annotations.hpp"

namespace sketchbot::hal::nao {

const char* to_string(UpdateType u) noexcept {
  switch (u) {
    case UpdateType::merge:
      return "Merge";
    case UpdateType::clear_all:
      return "ClearAll";
    case UpdateType::clear_after:
      return "ClearAfter";
    case UpdateType::clear_before:
      return "ClearBefore";
  }
  return "?";
}

namespace {
DcmLink* g_process_link = nullptr;

// Waits for the semaphore until `deadline_ns` on CLOCK_MONOTONIC. glibc 2.30+ has
// sem_clockwait; older C libraries (NAOqi OS 2.1's, for the NAOqi module) only the
// CLOCK_REALTIME sem_timedwait, so the deadline is moved onto that clock.
int wait_until(sem_t& s, std::int64_t deadline_ns) noexcept {
  SKETCHBOT_RT_BLOCKING_OK("the backend's own wait: the DCM's tick");
#if defined(__GLIBC__) && (__GLIBC__ > 2 || (__GLIBC__ == 2 && __GLIBC_MINOR__ >= 30))
  const timespec ts{static_cast<time_t>(deadline_ns / 1'000'000'000),
                    static_cast<long>(deadline_ns % 1'000'000'000)};
  return sem_clockwait(&s, CLOCK_MONOTONIC, &ts);
#else
  timespec mono{}, real{};
  clock_gettime(CLOCK_MONOTONIC, &mono);
  clock_gettime(CLOCK_REALTIME, &real);
  const std::int64_t left =
      deadline_ns - (static_cast<std::int64_t>(mono.tv_sec) * 1'000'000'000 + mono.tv_nsec);
  const std::int64_t r =
      static_cast<std::int64_t>(real.tv_sec) * 1'000'000'000 + real.tv_nsec + (left > 0 ? left : 0);
  const timespec ts{static_cast<time_t>(r / 1'000'000'000), static_cast<long>(r % 1'000'000'000)};
  return sem_timedwait(&s, &ts);
#endif
}
}  // namespace

void register_process_dcm_link(DcmLink* link) noexcept {
  g_process_link = link;
}
DcmLink* process_dcm_link() noexcept {
  return g_process_link;
}

std::string dcm_key(std::string_view joint, std::string_view what) {
  return std::string(joint) + "/" + std::string(what);
}

DcmBackend::DcmBackend(DcmOptions options, DcmLink& link, Clock& clock)
    : opt_(std::move(options)), link_(link), clock_(clock), arm_(opt_.arm) {}

DcmBackend::DcmBackend(DcmOptions options, std::unique_ptr<DcmLink> link, Clock& clock)
    : opt_(std::move(options)),
      owned_(std::move(link)),
      link_(*owned_),
      clock_(clock),
      arm_(opt_.arm) {}

DcmBackend::~DcmBackend() {
  close();
  if (sem_ok_) sem_destroy(&wake_);
}

Result<> DcmBackend::configure() {
  if (opt_.missed_cycles_fault < 1) return fail("dcm: missed_packets_fault must be >= 1");
  if (auto r = arm_.configure(); !r) return r;
  if (clock_.is_virtual() != link_.stepped()) {
    return fail(clock_.is_virtual()
                    ? "dcm: a virtual clock needs a DCM that the loop steps (the DCM fake)"
                    : "dcm: this DCM link is stepped by the loop; it needs the virtual clock");
  }
  std::vector<std::string> positions, hardness, sensed, status, temperature;
  for (std::string_view j : kJointNames) {
    positions.push_back(dcm_key(j, "Position/Actuator/Value"));
    hardness.push_back(dcm_key(j, "Hardness/Actuator/Value"));
    sensed.push_back(dcm_key(j, "Position/Sensor/Value"));
    status.push_back(dcm_key(j, "Temperature/Sensor/Status"));
    temperature.push_back(dcm_key(j, "Temperature/Sensor/Value"));
  }
  auto pa = link_.create_alias("sketchbot_position", positions);
  if (!pa) return fail("dcm: createAlias sketchbot_position: " + pa.error());
  auto ha = link_.create_alias("sketchbot_hardness", hardness);
  if (!ha) return fail("dcm: createAlias sketchbot_hardness: " + ha.error());
  position_alias_ = *pa;
  hardness_alias_ = *ha;
  auto pp = link_.sensor_pointers(sensed);
  auto hp = link_.sensor_pointers(hardness);
  auto sp = link_.sensor_pointers(status);
  auto tp = link_.sensor_pointers(temperature);
  std::vector<std::string> button_keys;
  for (const NaoButton& b : kNaoButtons) button_keys.push_back(b.dcm_key);
  auto bp = link_.sensor_pointers(button_keys);
  if (!bp) return fail("dcm: ALMemory: " + bp.error());
  button_ptr_ = std::move(*bp);
  if (!pp || !hp || !sp || !tp) {
    return fail("dcm: ALMemory: " + (!pp   ? pp.error()
                                     : !hp ? hp.error()
                                     : !sp ? sp.error()
                                           : tp.error()));
  }
  temperature_ptr_ = std::move(*tp);
  position_ptr_ = std::move(*pp);
  hardness_ptr_ = std::move(*hp);
  status_ptr_ = std::move(*sp);
  if (!sem_ok_) {
    if (sem_init(&wake_, 0, 0) != 0) return fail("dcm: sem_init failed");
    sem_ok_ = true;
  }
  configured_ = true;
  return ok();
}

// ---- DCM thread ----

void DcmBackend::send(const BodyCommand& c) noexcept {
  const std::int32_t t = link_.time_ms(0);
  const AliasCommand pc{position_alias_, UpdateType::clear_all, &t, 1, c.position.data(),
                        kJointCount};
  if (!link_.set_alias(pc)) failed_sends_.fetch_add(1, std::memory_order_relaxed);
  if (!hardness_sent_ || c.stiffness != sent_hardness_) {
    const AliasCommand hc{hardness_alias_, UpdateType::clear_all, &t, 1, c.stiffness.data(),
                          kJointCount};
    if (!link_.set_alias(hc)) failed_sends_.fetch_add(1, std::memory_order_relaxed);
    sent_hardness_ = c.stiffness;
    hardness_sent_ = true;
    hardness_sends_.fetch_add(1, std::memory_order_relaxed);
  }
}

void DcmBackend::send_ramp_down() noexcept {
  // Positions: where each joint stands now. Hardness: two timed values per joint, the DCM
  // interpolating between them (time-separate layout: values[joint * 2 + time]).
  BodyCommand hold{};
  for (std::size_t k = 0; k < kJointCount; ++k) hold.position[k] = *position_ptr_[k];
  const std::int32_t t = link_.time_ms(0);
  const AliasCommand pc{position_alias_, UpdateType::clear_all, &t, 1, hold.position.data(),
                        kJointCount};
  if (!link_.set_alias(pc)) failed_sends_.fetch_add(1, std::memory_order_relaxed);
  const auto cap = static_cast<float>(std::clamp(arm_.options().ramp_down_from, 0.0, 1.0));
  for (std::size_t k = 0; k < kJointCount; ++k) {
    ramp_values_[2 * k] = hardness_sent_ ? std::min(sent_hardness_[k], cap) : 0.0f;
    ramp_values_[2 * k + 1] = 0.0f;
  }
  const auto ramp_ms =
      static_cast<std::int32_t>(std::max<long>(1, std::lround(arm_.options().ramp_down_s * 1e3)));
  const std::array<std::int32_t, 2> times = {t, link_.time_ms(ramp_ms)};
  const AliasCommand hc{
      hardness_alias_, UpdateType::clear_all, times.data(), 2, ramp_values_.data(), kJointCount};
  if (!link_.set_alias(hc)) failed_sends_.fetch_add(1, std::memory_order_relaxed);
  sent_hardness_.fill(0.0f);
  hardness_sends_.fetch_add(1, std::memory_order_relaxed);
}

void DcmBackend::pre_process() noexcept {
  pre_cycles_.fetch_add(1, std::memory_order_relaxed);
  commands_.take();
  const Command& c = commands_.front();
  if (c.serial == 0 || watchdog_fired_.load(std::memory_order_acquire)) return;
  if (c.serial != last_serial_) {
    last_serial_ = c.serial;
    stale_cycles_ = 0;
    send(c.body);
    return;
  }
  // The loop has sent nothing new: after missed_cycles_fault cycles it is taken for gone, and
  // the body is sent limp from here, in the DCM's own thread.
  if (++stale_cycles_ >= static_cast<std::uint64_t>(opt_.missed_cycles_fault)) {
    send_ramp_down();
    watchdog_fired_.store(true, std::memory_order_release);
    watchdog_limp_.fetch_add(1, std::memory_order_relaxed);
  }
}

void DcmBackend::post_process() noexcept {
  Sensors& s = sensors_.back();
  for (std::size_t k = 0; k < kJointCount; ++k) {
    s.body.position[k] = *position_ptr_[k];
    s.body.stiffness[k] = *hardness_ptr_[k];
    s.body.temperature[k] = *temperature_ptr_[k];
    const float st = *status_ptr_[k];
    s.body.status[k] = static_cast<std::uint8_t>(std::clamp(st, 0.0f, 3.0f));
  }
  s.body.buttons = 0;
  for (std::size_t b = 0; b < kNaoButtons.size() && b < button_ptr_.size(); ++b)
    if (*button_ptr_[b] > kPressedAbove)
      s.body.buttons = static_cast<std::uint8_t>(s.body.buttons | kNaoButtons[b].bit);
  s.dcm_time_ms = link_.time_ms(0);
  s.cycle = ++post_cycles_;
  s.watchdog = watchdog_fired_.load(std::memory_order_relaxed);
  sensors_.publish();
  if (!link_.stepped()) sem_post(&wake_);
}

// ---- loop thread ----

void DcmBackend::publish(const BodyCommand& c) noexcept {
  Command& slot = commands_.back();
  slot.body = c;
  slot.serial = ++serial_;
  commands_.publish();
  last_ = c;
  wrote_since_read_ = true;
}

Status DcmBackend::next_cycle() noexcept {
  const std::int64_t cycle = link_.cycle_ns();
  if (link_.stepped()) {
    link_.step();
  } else {
    const std::int64_t now = clock_.now_ns();
    // Due 1.5 cycles after the last sensors; a caller later than that still waits half a
    // cycle, since the next postProcess is then about to run.
    const std::int64_t deadline =
        have_body_ ? std::max(last_ns_ + cycle * 3 / 2, now + cycle / 2) : now + cycle * 3 / 2;
    while (wait_until(wake_, deadline) != 0 && errno == EINTR) {
    }
    while (sem_trywait(&wake_) == 0) {  // more than one cycle passed: the newest wins
    }
  }
  const std::int64_t t = clock_.now_ns();
  if (!sensors_.take()) {
    ++missed_;
    ++missed_in_row_;
    max_missed_in_row_ =
        std::max<std::uint64_t>(max_missed_in_row_, static_cast<std::uint64_t>(missed_in_row_));
    last_ns_ = have_body_ ? last_ns_ + cycle : t;
    if (missed_in_row_ >= opt_.missed_cycles_fault) {
      if (fault_ == Fault::none) fault_ = Fault::missed;
      return Status::fault;
    }
    return Status::degraded;
  }
  const Sensors& s = sensors_.front();
  if (have_body_ && s.cycle > last_cycle_ + 1) skipped_ += s.cycle - last_cycle_ - 1;
  last_cycle_ = s.cycle;
  body_ = s.body;
  last_dcm_ms_ = s.dcm_time_ms;
  previous_ns_ = have_body_ ? last_ns_ : t;
  last_ns_ = t;
  have_body_ = true;
  missed_in_row_ = 0;
  ++cycles_;
  if (s.watchdog) {
    if (fault_ == Fault::none) fault_ = Fault::watchdog;
    return Status::fault;
  }
  if (arm_.check_temperature(body_) == Status::fault) {
    if (fault_ == Fault::none) fault_ = Fault::temperature;
    return Status::fault;
  }
  return Status::ok;
}

Status DcmBackend::read(JointState& state) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_ || !connected_ || !have_body_) return Status::fault;
  if (!wrote_since_read_) publish(last_);  // a tick without write(): the last command again
  wrote_since_read_ = false;
  const Status s = next_cycle();
  if (missed_in_row_ == 0) {
    arm_.measure(body_, static_cast<double>(last_ns_ - previous_ns_) * 1e-9, measured_);
    measured_.stamp_ns = static_cast<std::uint64_t>(last_ns_);
  }
  // A missed cycle gives the last measurement again (never the caller's untouched state).
  state = measured_;
  return s;
}

Status DcmBackend::write(const JointCommand& command) noexcept SKETCHBOT_NONBLOCKING {
  if (!configured_ || !connected_) return Status::fault;
  const bool finite = arm_.compose(command, 1.0, body_, out_);
  publish(out_);
  if (!finite) {
    if (fault_ == Fault::none) fault_ = Fault::command;
    return Status::fault;
  }
  return Status::ok;
}

Result<> DcmBackend::ramp(const BodyCommand& hold, double from, double to, const char* what,
                          long n) {
  for (long k = 1; k <= n; ++k) {
    const double scale = from + (to - from) * static_cast<double>(k) / static_cast<double>(n);
    arm_.compose_hold(hold, scale, body_, out_);
    publish(out_);
    const Status s = next_cycle();
    if (s == Status::fault && (fault_ == Fault::missed || fault_ == Fault::watchdog)) {
      return fail(std::string("dcm: ") + what + ": " +
                  (fault_ == Fault::missed
                       ? "no sensors from the DCM for " + std::to_string(missed_in_row_) + " cycles"
                       : std::string("preProcess went limp")) +
                  " while ramping the stiffness");
    }
  }
  return ok();
}

Result<> DcmBackend::activate() {
  if (!configured_) return fail("dcm: activate() before configure()");
  fault_ = Fault::none;
  have_body_ = false;
  missed_in_row_ = 0;
  serial_ = last_serial_ = 0;
  hardness_sent_ = false;
  watchdog_fired_.store(false);
  if (!connected_) {
    auto r = link_.connect([this] { pre_process(); }, [this] { post_process(); });
    if (!r) return fail("dcm: cannot hook into the DCM cycle: " + r.error());
    connected_ = true;
  }
  for (int i = 0; i < 100 && !have_body_; ++i) {
    missed_in_row_ = 0;
    (void)next_cycle();
  }
  if (!have_body_) return fail("dcm: no sensors from the DCM within 100 cycles");
  missed_ = 0;
  if (fault_ == Fault::temperature) {
    return fail("dcm: " + arm_.temperature_line() + "; not energising the arm");
  }
  arm_.capture_hold(body_);
  arm_.measure(body_, 0.0, measured_);
  measured_.stamp_ns = static_cast<std::uint64_t>(last_ns_);
  BodyCommand hold;
  arm_.hold_here(body_, hold);
  if (auto r = ramp(hold, 0.0, 1.0, "activate", arm_.ramp_steps(link_.cycle_ns())); !r) return r;
  if (fault_ == Fault::temperature) {
    return fail("dcm: " + arm_.temperature_line() + " during the stiffness ramp");
  }
  return ok();
}

Result<> DcmBackend::deactivate() {
  if (!connected_ || !have_body_) return ok();
  Result<> result = ok();
  if (!watchdog_fired_.load()) {
    // Set down, not dropped: at most ramp_down_from where it stands, then down to 0.
    BodyCommand hold = last_;
    arm_.cap_for_ramp_down(hold);
    missed_in_row_ = 0;
    result = ramp(hold, 1.0, 0.0, "deactivate", arm_.ramp_down_steps(link_.cycle_ns()));
    for (int i = 0; i < 3 && result; ++i) {
      NaoArm::compose_limp(body_, out_);
      publish(out_);
      (void)next_cycle();
    }
  }
  link_.disconnect();
  connected_ = false;
  return result;
}

void DcmBackend::close() noexcept {
  if (connected_) link_.disconnect();
  connected_ = false;
  configured_ = false;
}

BackendReport DcmBackend::report() const {
  BackendReport r;
  switch (fault_) {
    case Fault::none:
      break;
    case Fault::missed:
      r.fault = "dcm: " + std::to_string(opt_.missed_cycles_fault) +
                " DCM cycles in a row without sensors (postProcess did not run)";
      break;
    case Fault::temperature:
      r.fault = "dcm: " + arm_.temperature_line();
      break;
    case Fault::command:
      r.fault =
          "dcm: a command held a NaN or an infinity; the arm was held where it stood at the "
          "fault-hold stiffness, then ramped down";
      break;
    case Fault::watchdog:
      r.fault = "dcm: preProcess set the body down: no new command for " +
                std::to_string(opt_.missed_cycles_fault) +
                " DCM cycles, so it held every joint where it stood and had the DCM ramp the "
                "stiffness from at most " +
                std::to_string(arm_.options().ramp_down_from).substr(0, 4) + " to 0 over " +
                std::to_string(arm_.options().ramp_down_s).substr(0, 4) + " s";
      break;
  }
  r.lines.push_back("dcm: " + std::to_string(cycles_) + " cycles, " + std::to_string(missed_) +
                    " missed (at most " + std::to_string(max_missed_in_row_) + " in a row), " +
                    std::to_string(skipped_) + " skipped by a late loop; " +
                    std::to_string(hardness_sends_.load()) + " hardness commands");
  r.lines.push_back("dcm: " + arm_.temperature_line());
  auto d = [](auto v) { return static_cast<double>(v); };
  r.counters = {{"cycles", d(cycles_)},
                {"missed_cycles", d(missed_)},
                {"max_missed_in_row", d(max_missed_in_row_)},
                {"skipped_cycles", d(skipped_)},
                {"pre_process_calls", d(pre_cycles_.load())},
                {"hardness_commands", d(hardness_sends_.load())},
                {"failed_set_alias", d(failed_sends_.load())},
                {"watchdog_limp", d(watchdog_limp_.load())},
                {"very_hot_ticks", d(arm_.very_hot_ticks())},
                {"last_dcm_time_ms", d(last_dcm_ms_)}};
  return r;
}

}  // namespace sketchbot::hal::nao
