// The backend factory: a set-up's backend, built (factory.hpp).
#include "sketchbot/hal/backends/factory.hpp"

#include <array>
#include <utility>

#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/hal/nao/dcm_backend.hpp"
#include "sketchbot/hal/nao/sim/dcm_fake.hpp"
#include "sketchbot/hal/socketcan/socketcan_backend.hpp"

namespace sketchbot::hal::backends {

namespace {

using Made = Result<std::unique_ptr<Backend>>;

// One factory row per alternative of BackendSettings, as setup.cpp's RowOf<T>.
template <class T>
struct MakeOf;

template <>
struct MakeOf<loopback::LoopbackOptions> {
  static Made make(const Setup&, const loopback::LoopbackOptions& l, Clock& clock) {
    return Made(std::make_unique<loopback::LoopbackBackend>(l, clock));
  }
};

template <>
struct MakeOf<SocketCanSetup> {
  static Made make(const Setup&, const SocketCanSetup& c, Clock& clock) {
    return Made(std::make_unique<socketcan::SocketCanBackend>(
        c.socketcan.interface, c.socketcan.can.mit, c.socketcan.can.record_candump, clock));
  }
};

template <>
struct MakeOf<mock::MockOptions> {
  static Made make(const Setup&, const mock::MockOptions& m, Clock& clock) {
    return Made(std::make_unique<mock::MockBackend>(m, clock));
  }
};

template <>
struct MakeOf<Cia402ArmOptions> {
  static Made make(const Setup&, const Cia402ArmOptions& c, Clock& clock) {
    return Made(std::make_unique<Cia402Arm>(c, clock));
  }
};

template <>
struct MakeOf<nao::NaoSettings> {
  static Made make(const Setup& s, const nao::NaoSettings& n, Clock& clock) {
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
    return Made(std::make_unique<nao::DcmBackend>(n.dcm, dcm_fake(s, n, clock), clock));
  }
  // The DCM fake: the body with the set-up's table and, having weight, at its rest pose.
  static std::unique_ptr<nao::DcmLink> dcm_fake(const Setup& s, const nao::NaoSettings& n,
                                                Clock& clock) {
    nao::sim::DcmFakeOptions f;
    f.plant.time_constant_s = n.fake.lag_s;
    f.plant.delay_ticks = n.fake.delay_cycles;
    f.presses = n.fake.presses;
    if (auto t = nao_sim_table(s.robot)) {
      f.plant.table = *t;
      f.plant.table.z_m += n.fake.table_offset_m;
    }
    const auto& rest = s.robot.safety.rest_pose_rad;
    for (std::size_t i = 0; i < rest.size() && i < s.robot.joints.size(); ++i) {
      const int k = nao::joint_index(s.robot.joints[i].name);
      if (k >= 0) f.plant.initial_rad[static_cast<std::size_t>(k)] = rest[i];
    }
    return std::make_unique<nao::sim::DcmFake>(std::move(f), clock);
  }
};

template <class T>
Made make_one(const Setup& s, Clock& clock) {
  return MakeOf<T>::make(s, std::get<T>(s.backend), clock);
}

template <std::size_t... I>
constexpr std::array<Made (*)(const Setup&, Clock&), sizeof...(I)> makers_of(
    std::index_sequence<I...>) {
  return {&make_one<std::variant_alternative_t<I, BackendSettings>>...};
}

constexpr auto kMakers =
    makers_of(std::make_index_sequence<std::variant_size_v<BackendSettings>>{});

}  // namespace

Result<std::unique_ptr<Backend>> make_backend(const Setup& s, Clock& clock) {
  return kMakers[s.backend.index()](s, clock);
}

}  // namespace sketchbot::hal::backends
