#include "sketchbot/hal/backends/cia402_arm.hpp"

namespace sketchbot::hal::backends {

Cia402Arm::Cia402Arm(Cia402ArmOptions options, Clock& clock)
    : opt_(std::move(options)), clock_(clock) {}

Cia402Arm::~Cia402Arm() {
  close();
}

Result<> Cia402Arm::configure() {
  close();
  const bool inprocess = opt_.bus == "inprocess";
  if (inprocess && !opt_.simulate) {
    return fail(opt_.type + ": the in-process bus has no drives on it but simulated ones");
  }
  if (opt_.simulate && opt_.sim_drives.size() != opt_.drives.joints.size()) {
    return fail(opt_.type + ": one simulated drive per joint is needed (a sim block each)");
  }
  const std::vector<can::Filter> host_filters = canopen::Cia402Backend::filters(opt_.drives);
  can::Transport* host = nullptr;
  std::function<void()> idle;
  if (opt_.simulate) {
    const Clock& sim_clock = inprocess ? static_cast<const Clock&>(clock_) : monotonic_;
    sim_ = std::make_unique<canopen::sim::DriveSimulator>(opt_.sim_drives, opt_.sim_substep_s,
                                                          sim_clock);
    for (const canopen::sim::Fault& f : opt_.faults) sim_->inject(f);
  }
  if (inprocess) {
    bus_ = std::make_unique<can::InProcessBus>(clock_, "inprocess");
    const auto sim_filters = sim_->filters();
    can::InProcessEndpoint& sim_ep = bus_->attach(sim_filters, false, sim_.get());
    sim_->connect(sim_ep);
    host = &bus_->attach(host_filters, true);
    idle = [this] { sim_->poll(); };
  } else {
    if (opt_.simulate) {
      if (Result<> r = sim_socket_.open(opt_.bus, sim_->filters(), 0); !r.ok()) return r;
      sim_->connect(sim_socket_);
    }
    if (Result<> r = host_socket_.open(opt_.bus, host_filters); !r.ok()) return r;
    host = &host_socket_;
  }
  if (!opt_.record_candump.empty()) {
    recorder_ = std::make_unique<can::CandumpRecorder>();
    if (Result<> r = recorder_->open(opt_.record_candump, host->name()); !r.ok()) return r;
    recording_ = std::make_unique<can::RecordingTransport>(*host, *recorder_, clock_);
    host = recording_.get();
  }
  if (sim_) sim_->power_on();  // boot-ups go out; the backend resets them again anyway
  if (opt_.simulate && !inprocess) {
    stop_ = false;
    sim_thread_ = std::thread([this] {
      can::RxFrame rx;
      while (!stop_.load(std::memory_order_acquire)) {
        if (sim_socket_.receive(rx, 1'000'000) == can::RxStatus::frame) sim_->on_frame(rx);
        sim_->poll();
      }
    });
  }
  // The drives' deadlines on the simulator's clock: virtual in process, monotonic on a bus.
  Clock& drive_clock = inprocess ? clock_ : static_cast<Clock&>(monotonic_);
  drives_ = std::make_unique<canopen::Cia402Backend>(opt_.type, opt_.drives, *host, drive_clock,
                                                     pacing(), std::move(idle));
  return drives_->configure();
}

void Cia402Arm::close() noexcept {
  stop_.store(true, std::memory_order_release);
  if (sim_thread_.joinable()) sim_thread_.join();
  if (recorder_) recorder_->close();
  drives_.reset();
  recording_.reset();
  recorder_.reset();
  host_socket_.close();
  sim_socket_.close();
  bus_.reset();
  sim_.reset();
}

BackendReport Cia402Arm::report() const {
  BackendReport r = drives_ ? drives_->report() : BackendReport{};
  if (sim_) {
    int on = 0;
    for (std::size_t i = 0; i < sim_->drive_count(); ++i) {
      const bool e = sim_->state(i) == canopen::DriveState::operation_enabled;
      on += e ? 1 : 0;
      r.counters.emplace_back("sim." + sim_->spec(i).name + ".enabled", e ? 1.0 : 0.0);
    }
    r.lines.push_back("simulator: " + std::to_string(on) + " of " +
                      std::to_string(sim_->drive_count()) + " drives still in Operation enabled");
  }
  return r;
}

}  // namespace sketchbot::hal::backends
