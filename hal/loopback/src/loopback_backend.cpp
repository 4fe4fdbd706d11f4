#include "sketchbot/hal/loopback/loopback_backend.hpp"

namespace sketchbot::hal::loopback {

LoopbackBackend::LoopbackBackend(LoopbackOptions options, const Clock& clock)
    : opt_(std::move(options)), clock_(clock) {}

LoopbackBackend::~LoopbackBackend() {
  close();
}

Result<> LoopbackBackend::configure() {
  close();
  if (opt_.sim_joints.size() != opt_.mit.joints.size()) {
    return fail("loopback: one simulated actuator per joint is needed");
  }
  std::vector<can::Filter> reply_filters;
  for (const mit::MitJointSpec& j : opt_.mit.joints) {
    reply_filters.push_back(can::exact_standard_id(j.reply_id));
  }
  const bool inprocess = opt_.bus == "inprocess";
  const Clock& sim_clock = inprocess ? clock_ : static_cast<const Clock&>(monotonic_);
  sim_ =
      std::make_unique<mit::sim::ActuatorSimulator>(opt_.sim_joints, opt_.sim_substep_s, sim_clock);
  for (const mit::sim::Fault& f : opt_.faults) sim_->inject(f);
  can::Transport* host = nullptr;
  if (inprocess) {
    bus_ = std::make_unique<can::InProcessBus>(clock_, "inprocess");
    const auto cmd_filters = sim_->command_filters();
    can::InProcessEndpoint& sim_ep = bus_->attach(cmd_filters, false, sim_.get());
    sim_->connect(sim_ep);
    host = &bus_->attach(reply_filters, true);
  } else {
    if (Result<> r = sim_socket_.open(opt_.bus, sim_->command_filters(), 0); !r.ok()) return r;
    if (Result<> r = host_socket_.open(opt_.bus, reply_filters); !r.ok()) return r;
    sim_->connect(sim_socket_);
    host = &host_socket_;
  }
  if (!opt_.record_candump.empty()) {
    recorder_ = std::make_unique<can::CandumpRecorder>();
    if (Result<> r = recorder_->open(opt_.record_candump, host->name()); !r.ok()) return r;
    recording_ = std::make_unique<can::RecordingTransport>(*host, *recorder_, clock_);
    host = recording_.get();
  }
  // Reply deadlines on the simulator's clock: virtual in process, monotonic on a real bus.
  mit_ = std::make_unique<mit::MitCanBackend>("loopback", opt_.mit, *host, sim_clock, pacing());
  if (Result<> r = mit_->configure(); !r.ok()) return r;
  if (!inprocess) {
    stop_ = false;
    sim_thread_ = std::thread([this] {
      can::RxFrame rx;
      while (!stop_.load(std::memory_order_acquire)) {
        if (sim_socket_.receive(rx, 2'000'000) == can::RxStatus::frame) sim_->on_frame(rx);
        sim_->poll();
      }
    });
  }
  return ok();
}

BackendReport LoopbackBackend::report() const {
  BackendReport r = mit_ ? mit_->report() : BackendReport{};
  if (sim_) {
    int on = 0;
    for (std::size_t i = 0; i < sim_->joint_count(); ++i) {
      const bool m = sim_->motor_mode(i);
      on += m ? 1 : 0;
      r.counters.emplace_back("sim." + opt_.sim_joints[i].name + ".motor_on", m ? 1.0 : 0.0);
    }
    r.lines.push_back("simulator: " + std::to_string(on) + " of " +
                      std::to_string(sim_->joint_count()) + " actuators still in motor mode");
  }
  return r;
}

Result<> LoopbackBackend::activate() {
  if (!mit_) return fail("loopback: activate() before configure()");
  return mit_->activate();
}

Result<> LoopbackBackend::deactivate() {
  if (!mit_) return ok();
  return mit_->deactivate();
}

void LoopbackBackend::close() noexcept {
  stop_.store(true, std::memory_order_release);
  if (sim_thread_.joinable()) sim_thread_.join();
  if (recorder_) recorder_->close();
  mit_.reset();
  recording_.reset();
  recorder_.reset();
  host_socket_.close();
  sim_socket_.close();
  bus_.reset();
  sim_.reset();
}

}  // namespace sketchbot::hal::loopback
