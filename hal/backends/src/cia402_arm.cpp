#include "sketchbot/hal/backends/cia402_arm.hpp"

namespace sketchbot::hal::backends {

Cia402Arm::Cia402Arm(Cia402ArmOptions options, Clock& clock)
    : opt_(std::move(options)),
      clock_(clock),
      rig_({opt_.type, opt_.bus, opt_.record_candump, 1'000'000}, clock) {}

Cia402Arm::~Cia402Arm() {
  close();
}

Result<> Cia402Arm::configure() {
  close();
  const bool inprocess = rig_.inprocess();
  if (inprocess && !opt_.simulate) {
    return fail(opt_.type + ": the in-process bus has no drives on it but simulated ones");
  }
  if (opt_.simulate && opt_.sim_drives.size() != opt_.drives.joints.size()) {
    return fail(opt_.type + ": one simulated drive per joint is needed (a sim block each)");
  }
  if (opt_.simulate) {
    sim_ = std::make_unique<canopen::sim::DriveSimulator>(opt_.sim_drives, opt_.sim_substep_s,
                                                          rig_.peer_clock());
    for (const canopen::sim::Fault& f : opt_.faults) sim_->inject(f);
  }
  // The drives boot (their boot-ups go out; the backend resets them again anyway) and, on an
  // interface, their thread serves them from here on.
  if (Result<> r = rig_.open(canopen::Cia402Backend::filters(opt_.drives), sim_.get()); !r.ok())
    return r;
  // The drives' deadlines on the simulator's clock: virtual in process, monotonic on a bus.
  Clock& drive_clock = inprocess ? clock_ : static_cast<Clock&>(monotonic_);
  drives_ = std::make_unique<canopen::Cia402Backend>(opt_.type, opt_.drives, rig_.host(),
                                                     drive_clock, pacing(), rig_.idle());
  return drives_->configure();
}

void Cia402Arm::close() noexcept {
  drives_.reset();
  rig_.close();  // before the simulator: its thread serves it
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
