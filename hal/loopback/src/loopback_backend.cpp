#include "sketchbot/hal/loopback/loopback_backend.hpp"

namespace sketchbot::hal::loopback {

LoopbackBackend::LoopbackBackend(LoopbackOptions options, const Clock& clock)
    : opt_(std::move(options)),
      clock_(clock),
      rig_({"loopback", opt_.bus, opt_.record_candump, 2'000'000}, clock) {}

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
  const Clock& sim_clock = rig_.peer_clock();
  sim_ =
      std::make_unique<mit::sim::ActuatorSimulator>(opt_.sim_joints, opt_.sim_substep_s, sim_clock);
  for (const mit::sim::Fault& f : opt_.faults) sim_->inject(f);
  if (Result<> r = rig_.open(reply_filters, sim_.get()); !r.ok()) return r;
  // Reply deadlines on the simulator's clock: virtual in process, monotonic on a real bus.
  mit_ =
      std::make_unique<mit::MitCanBackend>("loopback", opt_.mit, rig_.host(), sim_clock, pacing());
  return mit_->configure();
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
  mit_.reset();
  rig_.close();  // before the simulator: its thread serves it
  sim_.reset();
}

}  // namespace sketchbot::hal::loopback
