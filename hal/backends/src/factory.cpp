// The backend factory: a set-up's backend, built (factory.hpp).
#include "sketchbot/hal/backends/factory.hpp"

#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/hal/nao/dcm_backend.hpp"
#include "sketchbot/hal/nao/sim/dcm_fake.hpp"
#include "sketchbot/hal/socketcan/socketcan_backend.hpp"

namespace sketchbot::hal::backends {

Result<std::unique_ptr<Backend>> make_backend(const Setup& s, Clock& clock) {
  using Made = Result<std::unique_ptr<Backend>>;
  if (const auto* l = std::get_if<loopback::LoopbackOptions>(&s.backend)) {
    return Made(std::make_unique<loopback::LoopbackBackend>(*l, clock));
  }
  if (const auto* c = std::get_if<SocketCanSetup>(&s.backend)) {
    return Made(std::make_unique<socketcan::SocketCanBackend>(
        c->socketcan.interface, c->socketcan.can.mit, c->socketcan.can.record_candump, clock));
  }
  if (const auto* m = std::get_if<mock::MockOptions>(&s.backend)) {
    return Made(std::make_unique<mock::MockBackend>(*m, clock));
  }
  if (const auto* c = std::get_if<Cia402ArmOptions>(&s.backend)) {
    return Made(std::make_unique<Cia402Arm>(*c, clock));
  }
  const auto& n = std::get<nao::NaoSettings>(s.backend);
  if (n.interface == nao::Interface::lola) {
    return Made(std::make_unique<nao::LolaBackend>(n.lola, clock));
  }
  if (n.link == nao::DcmLinkKind::naoqi) {
    nao::DcmLink* link = nao::process_dcm_link();
    if (link == nullptr) {
      return fail(s.robot.source_file +
                  ": backend.dcm.link naoqi: no NAOqi DCM in this process; the real DCM is "
                  "reached only from inside NAOqi, by the sketchbot module built with the "
                  "NAOqi SDK (docs/nao.md). Use link: fake to run against the DCM fake");
    }
    return Made(std::make_unique<nao::DcmBackend>(n.dcm, *link, clock));
  }
  nao::sim::DcmFakeOptions f;
  f.plant.time_constant_s = n.fake.lag_s;
  f.plant.delay_ticks = n.fake.delay_cycles;
  if (auto t = nao_sim_table(s.robot)) {
    f.plant.table = *t;
    f.plant.table.z_m += n.fake.table_offset_m;
  }
  // A body with weight starts where it can rest limp: the set-up's rest pose, if it has one.
  for (std::size_t i = 0; i < s.robot.safety.rest_pose_rad.size() && i < s.robot.joints.size();
       ++i) {
    const int k = nao::joint_index(s.robot.joints[i].name);
    if (k >= 0) f.plant.initial_rad[static_cast<std::size_t>(k)] = s.robot.safety.rest_pose_rad[i];
  }
  return Made(std::make_unique<nao::DcmBackend>(
      n.dcm, std::make_unique<nao::sim::DcmFake>(std::move(f), clock), clock));
}

}  // namespace sketchbot::hal::backends
