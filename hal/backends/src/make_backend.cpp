#include "sketchbot/hal/backends/make_backend.hpp"

#include <algorithm>
#include <cmath>

#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/hal/nao/dcm_backend.hpp"
#include "sketchbot/hal/nao/sim/dcm_fake.hpp"
#include "sketchbot/hal/socketcan/socketcan_backend.hpp"

namespace sketchbot::hal {
namespace {

can::Range range(const std::array<double, 2>& a) {
  return {a[0], a[1]};
}

can::MitVariant variant(config::MitVariant v) {
  switch (v) {
    case config::MitVariant::katz:
      return can::MitVariant::katz;
    case config::MitVariant::damiao:
      return can::MitVariant::damiao;
    case config::MitVariant::cubemars:
      break;
  }
  return can::MitVariant::cubemars;
}

can::MitRanges ranges(const config::ActuatorConfig& a) {
  can::MitRanges r;
  r.position_rad = range(a.position_rad);
  r.velocity_rad_s = range(a.velocity_rad_s);
  r.torque_nm = range(a.torque_nm);
  r.kp = range(a.kp);
  r.kd = range(a.kd);
  return r;
}

}  // namespace

MitBackendOptions mit_options(const config::RobotConfig& cfg) {
  MitBackendOptions o;
  for (const config::JointConfig& j : cfg.joints) {
    MitJointSpec s;
    s.name = j.name;
    s.can_id = j.can_id.value_or(0);
    s.reply_id = j.can_reply_id.value_or(0);
    s.direction = j.direction;
    s.gear_ratio = j.gear_ratio;
    s.offset_rad = j.offset_rad;
    if (j.actuator) {
      s.ranges = ranges(*j.actuator);
      s.variant = variant(j.actuator->variant);
    }
    o.joints.push_back(std::move(s));
  }
  o.silent_cycles = cfg.backend.silent_cycles;
  o.reply_timeout_ns = static_cast<std::int64_t>(std::llround(cfg.backend.reply_timeout_s * 1e9));
  o.bitrate_bit_s = cfg.backend.bitrate_bit_s;
  o.period_s = cfg.loop.period_s;
  return o;
}

std::vector<sim::SimJoint> sim_joints(const config::RobotConfig& cfg) {
  std::vector<sim::SimJoint> out;
  for (const config::JointConfig& j : cfg.joints) {
    sim::SimJoint s;
    s.name = j.name;
    s.can_id = j.can_id.value_or(0);
    s.reply_id = j.can_reply_id.value_or(0);
    if (j.actuator) {
      s.ranges = ranges(*j.actuator);
      s.variant = variant(j.actuator->variant);
    }
    double q0 = std::clamp(j.hold_rad.value_or(0.0), j.min_rad, j.max_rad);
    if (j.sim) {
      const config::SimActuatorConfig& c = *j.sim;
      s.params.inertia_kg_m2 = c.inertia_kg_m2;
      s.params.viscous_nm_s_rad = c.viscous_nm_s_rad;
      s.params.coulomb_nm = c.coulomb_nm;
      s.params.torque_limit_nm = c.torque_limit_nm;
      s.params.gravity_nm = c.gravity_nm;
      s.params.gravity_zero_rad = c.gravity_zero_rad;
      s.params.encoder_counts_per_rev = c.encoder_counts_per_rev;
      if (c.initial_rad) q0 = *c.initial_rad;
    }
    s.initial_position_rad = j.direction * j.gear_ratio * q0 + j.offset_rad;
    out.push_back(std::move(s));
  }
  return out;
}

std::vector<sim::Fault> sim_faults(const config::RobotConfig& cfg) {
  std::vector<sim::Fault> out;
  for (const config::SimFaultConfig& c : cfg.backend.sim_faults) {
    sim::Fault f;
    switch (c.kind) {
      case config::SimFaultKind::silent:
        f.kind = sim::FaultKind::silent;
        break;
      case config::SimFaultKind::stuck_encoder:
        f.kind = sim::FaultKind::stuck_encoder;
        break;
      case config::SimFaultKind::garbage:
        f.kind = sim::FaultKind::garbage;
        break;
      case config::SimFaultKind::nan:
        f.kind = sim::FaultKind::nan;
        break;
      case config::SimFaultKind::late:
        f.kind = sim::FaultKind::late;
        break;
      case config::SimFaultKind::wrong_id:
        f.kind = sim::FaultKind::wrong_id;
        break;
      case config::SimFaultKind::bus_off:
        f.kind = sim::FaultKind::bus_off;
        break;
      case config::SimFaultKind::encoder_offset:
        f.kind = sim::FaultKind::encoder_offset;
        break;
    }
    f.joint = -1;
    for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
      if (cfg.joints[i].name == c.joint) f.joint = static_cast<int>(i);
    }
    f.after_frames = c.after_frames;
    f.delay_ns = static_cast<std::int64_t>(std::llround(c.delay_s * 1e9));
    // At the actuator: the joint's offset through its direction and gear.
    if (f.joint >= 0) {
      const config::JointConfig& j = cfg.joints[static_cast<std::size_t>(f.joint)];
      f.offset_rad = j.direction * j.gear_ratio * c.offset_rad;
    }
    out.push_back(f);
  }
  return out;
}

MockOptions mock_options(const config::RobotConfig& cfg) {
  const config::MockBackendConfig& m = cfg.backend.mock;
  MockOptions o;
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    const config::JointConfig& j = cfg.joints[i];
    o.joint_names.push_back(j.name);
    if (i < kMaxJoints) {
      o.initial_position_rad[i] = std::clamp(j.hold_rad.value_or(0.0), j.min_rad, j.max_rad);
    }
  }
  auto ns = [](double s) { return static_cast<std::int64_t>(std::llround(s * 1e9)); };
  o.interface = m.position_interface ? CommandInterface::position : CommandInterface::effort;
  o.hardware_pacing = m.hardware_pacing;
  o.tick_ns = ns(m.tick_s);
  o.tick_jitter_ns = ns(m.tick_jitter_s);
  o.write_delay_ns = ns(m.write_delay_s);
  o.delay_from_cycle = static_cast<std::uint64_t>(m.delay_from_cycle);
  o.delay_cycles = static_cast<std::uint64_t>(m.delay_cycles);
  o.drop_from_cycle = m.drop_from_cycle;
  o.drop_cycles = static_cast<std::uint64_t>(m.drop_cycles);
  o.drop_every = static_cast<std::uint64_t>(m.drop_every);
  o.read_fault_at_cycle = m.read_fault_at_cycle;
  o.write_fault_at_cycle = m.write_fault_at_cycle;
  o.fail_activate = m.fail_activate;
  o.fail_deactivate = m.fail_deactivate;
  return o;
}

Result<nao::NaoArmOptions> nao_arm_options(const config::RobotConfig& cfg) {
  nao::NaoArmOptions o;
  for (std::size_t i = 0; i < cfg.joints.size() && i < kMaxJoints; ++i) {
    const config::JointConfig& j = cfg.joints[i];
    o.joint_names.push_back(j.name);
    o.min_rad[i] = j.min_rad;
    o.max_rad[i] = j.max_rad;
    o.stiffness[i] = j.stiffness;
  }
  for (const auto& [name, stiffness] : cfg.backend.nao.other_joints) {
    const int k = nao::joint_index(name);
    if (k < 0)
      return fail(cfg.source_file + ": backend.other_joints: '" + name + "' is not a NAO joint");
    if (cfg.joint(name) != nullptr) {
      return fail(cfg.source_file + ": backend.other_joints." + name +
                  ": the arm drives this joint; its stiffness is joints[].stiffness");
    }
    o.other_stiffness[static_cast<std::size_t>(k)] = stiffness;
  }
  o.ramp_s = cfg.backend.nao.stiffness_ramp_s;
  return o;
}

Result<nao::LolaOptions> lola_options(const config::RobotConfig& cfg) {
  auto arm = nao_arm_options(cfg);
  if (!arm) return fail(arm.error());
  nao::LolaOptions o;
  o.socket_path = cfg.backend.lola_socket;
  o.arm = std::move(*arm);
  o.missed_packets_fault = cfg.backend.nao.missed_packets_fault;
  o.connect_timeout_s = cfg.backend.nao.connect_timeout_s;
  return o;
}

Result<std::unique_ptr<Backend>> make_backend(const config::RobotConfig& cfg, Clock& clock) {
  switch (cfg.backend.type) {
    case config::BackendType::loopback: {
      LoopbackOptions o;
      o.mit = mit_options(cfg);
      o.sim_joints = sim_joints(cfg);
      o.sim_substep_s = cfg.backend.sim_substep_s;
      o.bus = cfg.backend.loopback_bus;
      o.record_candump = cfg.backend.record_candump;
      o.faults = sim_faults(cfg);
      return std::unique_ptr<Backend>(std::make_unique<LoopbackBackend>(std::move(o), clock));
    }
    case config::BackendType::socketcan:
      return std::unique_ptr<Backend>(std::make_unique<SocketCanBackend>(
          cfg.backend.socketcan_interface, mit_options(cfg), cfg.backend.record_candump, clock));
    case config::BackendType::mock:
      return std::unique_ptr<Backend>(std::make_unique<MockBackend>(mock_options(cfg), clock));
    case config::BackendType::nao:
      if (cfg.backend.nao_interface == config::NaoInterface::lola) {
        auto o = lola_options(cfg);
        if (!o) return fail(o.error());
        return std::unique_ptr<Backend>(std::make_unique<nao::LolaBackend>(std::move(*o), clock));
      }
      {
        auto arm = nao_arm_options(cfg);
        if (!arm) return fail(arm.error());
        nao::DcmOptions o;
        o.arm = std::move(*arm);
        o.missed_cycles_fault = cfg.backend.nao.missed_packets_fault;
        if (cfg.backend.nao.dcm_link == config::DcmLink::naoqi) {
          nao::DcmLink* link = nao::process_dcm_link();
          if (link == nullptr) {
            return fail(cfg.source_file +
                        ": backend.dcm.link naoqi: no NAOqi DCM in this process; the real DCM is "
                        "reached only from inside NAOqi, by the sketchbot module built with the "
                        "NAOqi SDK (docs/nao.md). Use link: fake to run against the DCM fake");
          }
          return std::unique_ptr<Backend>(
              std::make_unique<nao::DcmBackend>(std::move(o), *link, clock));
        }
        nao::sim::DcmFakeOptions f;
        for (const config::JointConfig& j : cfg.joints) {
          const int k = nao::joint_index(j.name);
          if (k >= 0 && j.sim && j.sim->initial_rad)
            f.plant.initial_rad[static_cast<std::size_t>(k)] = *j.sim->initial_rad;
        }
        f.plant.time_constant_s = cfg.backend.nao.dcm_fake_lag_s;
        f.plant.delay_ticks = cfg.backend.nao.dcm_fake_delay_cycles;
        return std::unique_ptr<Backend>(std::make_unique<nao::DcmBackend>(
            std::move(o), std::make_unique<nao::sim::DcmFake>(std::move(f), clock), clock));
      }
  }
  return fail("unknown backend");
}

}  // namespace sketchbot::hal
