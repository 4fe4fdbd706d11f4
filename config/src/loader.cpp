#include "sketchbot/config/loader.hpp"

#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <span>

#include "sketchbot/config/yaml_reader.hpp"

namespace sketchbot::config {
namespace {

constexpr Choice<ArmModel> kArmModels[] = {
    {"nao_right_arm_reduced", ArmModel::nao_right_arm_reduced},
    {"nao_right_arm_reduced_paper", ArmModel::nao_right_arm_reduced_paper},
    {"nao_right_arm_5dof", ArmModel::nao_right_arm_5dof},
};
constexpr Choice<CalibrationMethod> kMethods[] = {
    {"four-point", CalibrationMethod::four_point},
    {"lsq", CalibrationMethod::lsq},
    {"rigid", CalibrationMethod::rigid},
};
constexpr Choice<ClockMode> kClocks[] = {
    {"real", ClockMode::real},
    {"virtual", ClockMode::virtual_clock},
    {"backend", ClockMode::backend},
};
constexpr Choice<PermissionPolicy> kPolicies[] = {
    {"warn", PermissionPolicy::warn},
    {"refuse", PermissionPolicy::refuse},
};
constexpr Choice<SimFaultKind> kSimFaults[] = {
    {"silent", SimFaultKind::silent},   {"stuck_encoder", SimFaultKind::stuck_encoder},
    {"garbage", SimFaultKind::garbage}, {"nan", SimFaultKind::nan},
    {"late", SimFaultKind::late},       {"wrong_id", SimFaultKind::wrong_id},
    {"bus_off", SimFaultKind::bus_off}, {"encoder_offset", SimFaultKind::encoder_offset},
};
constexpr Choice<BackendType> kBackends[] = {
    {"loopback", BackendType::loopback},
    {"socketcan", BackendType::socketcan},
    {"nao", BackendType::nao},
    {"mock", BackendType::mock},
};
// The mock backend: command interface (position?) and pacing (hardware?).
constexpr Choice<bool> kMockInterfaces[] = {{"effort", false}, {"position", true}};
constexpr Choice<DcmLink> kDcmLinks[] = {{"fake", DcmLink::fake}, {"naoqi", DcmLink::naoqi}};
// Every NAO joint, as LoLA and the DCM name them (hal/nao/joints.hpp has their order).
constexpr std::string_view kNaoJoints[] = {
    "HeadYaw",    "HeadPitch",   "LShoulderPitch", "LShoulderRoll",  "LElbowYaw",
    "LElbowRoll", "LWristYaw",   "LHipYawPitch",   "LHipRoll",       "LHipPitch",
    "LKneePitch", "LAnklePitch", "LAnkleRoll",     "RHipRoll",       "RHipPitch",
    "RKneePitch", "RAnklePitch", "RAnkleRoll",     "RShoulderPitch", "RShoulderRoll",
    "RElbowYaw",  "RElbowRoll",  "RWristYaw",      "LHand",          "RHand"};
constexpr Choice<bool> kMockPacings[] = {{"loop", false}, {"hardware", true}};
constexpr Choice<NaoInterface> kNaoInterfaces[] = {
    {"dcm", NaoInterface::dcm},
    {"lola", NaoInterface::lola},
};

constexpr Choice<MitVariant> kVariants[] = {
    {"katz", MitVariant::katz},
    {"cubemars", MitVariant::cubemars},
    {"damiao", MitVariant::damiao},
};

constexpr double kMaxLength_m = 10.0;  // nothing we drive is bigger
constexpr double kMaxAngle_rad = 4 * std::numbers::pi;
constexpr std::uint32_t kMaxStdCanId = 0x7FF;

// Assigns when the reader produced a value (errors are already in the Diagnostics).
template <class T, class U>
void set(T& field, const std::optional<U>& v) {
  if (v) field = static_cast<T>(*v);
}

class Loader {
 public:
  explicit Loader(Diagnostics& diag) : diag_(diag), r_(diag) {}

  std::optional<RobotConfig> run(const Document& doc) {
    RobotConfig cfg;
    cfg.source_file = diag_.file();
    MapReader top(r_, doc.root());
    if (!top.valid()) return std::nullopt;

    if (const Node* v = top.required("version")) {
      if (auto ver = r_.integer(*v, "version"); ver && *ver != kConfigVersion) {
        r_.error(*v, "version",
                 "unsupported config version " + std::to_string(*ver) + " (this build reads " +
                     std::to_string(kConfigVersion) + ")");
      }
    }
    if (const Node* v = top.optional("name")) set(cfg.name, r_.string(*v, "name"));
    if (auto m = top.required_map("arm")) read_arm(*m, cfg.arm);
    const Node* joints = top.required("joints");
    const Mark joints_mark = top.key_mark("joints");
    if (auto m = top.required_map("table")) read_table(*m, cfg.table);
    if (auto m = top.required_map("calibration")) read_calibration(*m, cfg.calibration);
    if (auto m = top.optional_map("loop")) read_loop(*m, cfg.loop);
    if (auto m = top.required_map("backend")) read_backend(*m, cfg.backend);
    if (auto m = top.optional_map("tool")) read_tool(*m, cfg.tool);
    if (auto m = top.optional_map("motion")) read_motion(*m, cfg.motion);
    if (auto m = top.optional_map("safety")) read_safety(*m, cfg.safety);
    top.finish();
    if (joints != nullptr) read_joints(*joints, joints_mark, cfg);

    if (diag_.ok()) check_whole(cfg);
    if (!diag_.ok()) return std::nullopt;
    return cfg;
  }

 private:
  void read_arm(MapReader& m, ArmConfig& arm) {
    if (const Node* v = m.required("model")) {
      set(arm.model, r_.choice<ArmModel>(*v, m.path("model"), kArmModels));
    }
    if (auto g = m.required_map("geometry_m")) {
      auto len = [&](std::string_view key, double& out) {
        if (const Node* v = g->required(key)) {
          set(out, r_.number_above(*v, g->path(key), 0.0, kMaxLength_m));
        }
      };
      len("shoulder_offset_y", arm.geometry.shoulder_offset_y_m);
      len("shoulder_offset_z", arm.geometry.shoulder_offset_z_m);
      len("upper_arm_length", arm.geometry.upper_arm_length_m);
      len("elbow_offset_y", arm.geometry.elbow_offset_y_m);
      len("lower_arm_length", arm.geometry.lower_arm_length_m);
      len("hand_offset_x", arm.geometry.hand_offset_x_m);
      g->finish();
    }
    m.finish();
  }

  void read_pid(MapReader& m, PidGains& pid) {
    auto gain = [&](std::string_view key, double& out, bool required) {
      const Node* v = required ? m.required(key) : m.optional(key);
      if (v != nullptr) set(out, r_.number_in(*v, m.path(key), 0.0, 1e300));
    };
    gain("kp", pid.kp, true);
    gain("ki", pid.ki, true);
    gain("kd", pid.kd, true);
    gain("integral_limit", pid.integral_limit, true);
    // No "0 = unlimited": every joint's PID output is clamped, so the actuator's torque check
    // (and the robot) always has a bound.
    if (const Node* v = m.required("output_limit")) {
      set(pid.output_limit, r_.number_above(*v, m.path("output_limit"), 0.0, 1e6));
    }
    gain("derivative_cutoff_hz", pid.derivative_cutoff_hz, false);
    m.finish();
  }

  void read_joints(const Node& list, Mark list_mark, RobotConfig& cfg) {
    if (!r_.list(list, "joints")) return;
    if (list.items.empty() || list.items.size() > kMaxJoints) {
      diag_.error(list_mark, "joints: expected 1 to " + std::to_string(kMaxJoints) +
                                 " joints, got " + std::to_string(list.items.size()));
      return;
    }
    for (std::size_t i = 0; i < list.items.size(); ++i) {
      const Node& item = *list.items[i];
      const std::string path = Reader::item_path("joints", i);
      MapReader m(r_, item, path, item.mark);
      if (!m.valid()) continue;
      JointConfig j;
      j.mark = item.mark;
      if (const Node* v = m.required("name")) set(j.name, r_.string(*v, m.path("name")));
      if (const Node* v = m.required("limits_rad")) {
        if (auto lim = r_.numbers<2>(*v, m.path("limits_rad"))) {
          if ((*lim)[0] >= (*lim)[1]) {
            r_.error(*v, m.path("limits_rad"), "the lower limit must be below the upper limit");
          } else if (std::abs((*lim)[0]) > kMaxAngle_rad || std::abs((*lim)[1]) > kMaxAngle_rad) {
            r_.error(*v, m.path("limits_rad"), "limits beyond ±4π rad are not joint limits");
          } else {
            j.min_rad = (*lim)[0];
            j.max_rad = (*lim)[1];
          }
        }
      }
      if (const Node* v = m.required("max_speed_rad_s")) {
        // A lower bound too: speeds near 0 make paths (and the samples that check them) endless.
        set(j.max_speed_rad_s, r_.number_in(*v, m.path("max_speed_rad_s"), 0.01, 1000.0));
      }
      if (auto pid = m.required_map("pid")) read_pid(*pid, j.pid);
      if (const Node* v = m.optional("hold_rad")) {
        if (auto h = r_.number(*v, m.path("hold_rad"))) {
          const bool limits_known = j.min_rad < j.max_rad;  // else already reported
          if (limits_known && (*h < j.min_rad || *h > j.max_rad)) {
            r_.error(*v, m.path("hold_rad"), "the held angle lies outside the joint's limits");
          } else {
            j.hold_rad = *h;
          }
        }
      }
      if (const Node* v = m.optional("can_id")) {
        set(j.can_id, r_.integer_in(*v, m.path("can_id"), 0, kMaxStdCanId));
      }
      if (const Node* v = m.optional("can_reply_id")) {
        set(j.can_reply_id, r_.integer_in(*v, m.path("can_reply_id"), 0, kMaxStdCanId));
      }
      if (const Node* v = m.optional("direction")) {
        if (auto d = r_.integer(*v, m.path("direction"))) {
          if (*d != 1 && *d != -1) {
            r_.error(*v, m.path("direction"), "expected 1 or -1, got " + describe(*v));
          } else {
            j.direction = static_cast<int>(*d);
          }
        }
      }
      if (const Node* v = m.optional("offset_rad")) {
        set(j.offset_rad, r_.number_in(*v, m.path("offset_rad"), -kMaxAngle_rad, kMaxAngle_rad));
      }
      if (const Node* v = m.optional("gear_ratio")) {
        set(j.gear_ratio, r_.number_above(*v, m.path("gear_ratio"), 0.0, 1e4));
      }
      if (auto imp = m.optional_map("impedance")) {
        if (const Node* v = imp->required("kp")) {
          set(j.impedance_kp, r_.number_in(*v, imp->path("kp"), 0.0, 1e5));
        }
        if (const Node* v = imp->required("kd")) {
          set(j.impedance_kd, r_.number_in(*v, imp->path("kd"), 0.0, 1e4));
        }
        imp->finish();
      }
      if (const Node* v = m.optional("stiffness")) {
        set(j.stiffness, r_.number_in(*v, m.path("stiffness"), 0.0, 1.0));
      }
      if (auto a = m.optional_map("actuator")) j.actuator = read_actuator(*a);
      if (auto sm = m.optional_map("sim")) j.sim = read_sim(*sm);
      m.finish();
      cfg.joints.push_back(std::move(j));
    }
  }

  // [min, max] with min < max, both within ±limit.
  std::optional<std::array<double, 2>> span(MapReader& m, std::string_view key, double limit,
                                            bool required) {
    const Node* v = required ? m.required(key) : m.optional(key);
    if (v == nullptr) return std::nullopt;
    auto s = r_.numbers<2>(*v, m.path(key));
    if (!s) return std::nullopt;
    if (!((*s)[0] < (*s)[1]) || std::abs((*s)[0]) > limit || std::abs((*s)[1]) > limit) {
      r_.error(*v, m.path(key),
               "expected [min, max] with min < max, within ±" + std::to_string(limit));
      return std::nullopt;
    }
    return s;
  }

  ActuatorConfig read_actuator(MapReader& m) {
    ActuatorConfig a;
    if (const Node* v = m.optional("model")) set(a.model, r_.string(*v, m.path("model")));
    if (const Node* v = m.required("variant")) {
      set(a.variant, r_.choice<MitVariant>(*v, m.path("variant"), kVariants));
    }
    set(a.position_rad, span(m, "position_rad", 1000.0, true));
    set(a.velocity_rad_s, span(m, "velocity_rad_s", 10000.0, true));
    set(a.torque_nm, span(m, "torque_nm", 10000.0, true));
    set(a.kp, span(m, "kp", 1e6, false));
    set(a.kd, span(m, "kd", 1e6, false));
    m.finish();
    return a;
  }

  SimActuatorConfig read_sim(MapReader& m) {
    SimActuatorConfig s;
    if (const Node* v = m.required("inertia_kg_m2")) {
      set(s.inertia_kg_m2, r_.number_above(*v, m.path("inertia_kg_m2"), 0.0, 1e3));
    }
    if (const Node* v = m.required("viscous_nm_s_rad")) {
      set(s.viscous_nm_s_rad, r_.number_in(*v, m.path("viscous_nm_s_rad"), 0.0, 1e4));
    }
    if (const Node* v = m.optional("coulomb_nm")) {
      set(s.coulomb_nm, r_.number_in(*v, m.path("coulomb_nm"), 0.0, 1e4));
    }
    if (const Node* v = m.required("torque_limit_nm")) {
      set(s.torque_limit_nm, r_.number_above(*v, m.path("torque_limit_nm"), 0.0, 1e4));
    }
    if (const Node* v = m.optional("gravity_nm")) {
      set(s.gravity_nm, r_.number_in(*v, m.path("gravity_nm"), 0.0, 1e4));
    }
    if (const Node* v = m.optional("gravity_zero_rad")) {
      set(s.gravity_zero_rad,
          r_.number_in(*v, m.path("gravity_zero_rad"), -kMaxAngle_rad, kMaxAngle_rad));
    }
    if (const Node* v = m.optional("encoder_counts_per_rev")) {
      set(s.encoder_counts_per_rev,
          r_.integer_in(*v, m.path("encoder_counts_per_rev"), 0, 1 << 30));
    }
    if (const Node* v = m.optional("initial_rad")) {
      if (auto x = r_.number_in(*v, m.path("initial_rad"), -kMaxAngle_rad, kMaxAngle_rad)) {
        s.initial_rad = *x;
      }
    }
    m.finish();
    return s;
  }

  void read_table(MapReader& m, TableConfig& t) {
    if (auto region = m.required_map("region_m")) {
      auto span = [&](std::string_view key, double& lo, double& hi) {
        const Node* v = region->required(key);
        if (v == nullptr) return;
        if (auto s = r_.numbers<2>(*v, region->path(key))) {
          if ((*s)[0] >= (*s)[1]) {
            r_.error(*v, region->path(key),
                     "expected [min, max] with min < max (zero-size region)");
          } else {
            lo = (*s)[0];
            hi = (*s)[1];
          }
        }
      };
      span("x", t.x_min_m, t.x_max_m);
      span("y", t.y_min_m, t.y_max_m);
      region->finish();
    }
    if (const Node* v = m.required("drawing_height_m")) {
      set(t.drawing_height_m,
          r_.number_in(*v, m.path("drawing_height_m"), -kMaxLength_m, kMaxLength_m));
    }
    if (const Node* v = m.required("pen_up_lift_m")) {
      set(t.pen_up_lift_m, r_.number_above(*v, m.path("pen_up_lift_m"), 0.0, 0.2));
    }
    m.finish();
  }

  void read_calibration(MapReader& m, CalibrationConfig& c) {
    const Node* transform = m.optional("table_to_robot");
    const Node* pairs = m.optional("point_pairs");
    const Node* method = m.optional("method");
    if ((transform == nullptr) == (pairs == nullptr)) {
      diag_.error(m.mark(), m.path() +
                                ": expected exactly one of 'table_to_robot' (a 3x4 "
                                "transform) or 'point_pairs'");
    }
    if (transform != nullptr) {
      const std::string path = m.path("table_to_robot");
      if (r_.list(*transform, path) && transform->items.size() != 3) {
        r_.error(*transform, path,
                 "expected 3 rows [a, b, c, t] of the affine transform, got " +
                     std::to_string(transform->items.size()));
      } else if (transform->kind == NodeKind::sequence) {
        std::array<std::array<double, 4>, 3> t{};
        bool ok = true;
        for (std::size_t i = 0; i < 3; ++i) {
          auto row = r_.numbers<4>(*transform->items[i], Reader::item_path(path, i));
          if (row)
            t[i] = *row;
          else
            ok = false;
        }
        if (ok) {
          const double det = t[0][0] * (t[1][1] * t[2][2] - t[1][2] * t[2][1]) -
                             t[0][1] * (t[1][0] * t[2][2] - t[1][2] * t[2][0]) +
                             t[0][2] * (t[1][0] * t[2][1] - t[1][1] * t[2][0]);
          if (std::abs(det) < 1e-9) {
            r_.error(*transform, path,
                     "the 3x3 part is singular (determinant " + std::to_string(det) +
                         "): not a transform");
          } else {
            c.table_to_robot = t;
          }
        }
      }
      if (method != nullptr) {
        r_.error(*method, m.path("method"), "'method' goes with 'point_pairs', not a transform");
      }
    }
    if (pairs != nullptr) {
      if (method != nullptr)
        set(c.method, r_.choice<CalibrationMethod>(*method, m.path("method"), kMethods));
      const std::string path = m.path("point_pairs");
      if (r_.list(*pairs, path)) {
        for (std::size_t i = 0; i < pairs->items.size(); ++i) {
          const Node& item = *pairs->items[i];
          MapReader pm(r_, item, Reader::item_path(path, i), item.mark);
          if (!pm.valid()) continue;
          PointPair p;
          bool ok = true;
          if (const Node* v = pm.required("table")) {
            auto a = r_.numbers<3>(*v, pm.path("table"));
            if (a)
              p.table_m = *a;
            else
              ok = false;
          }
          if (const Node* v = pm.required("robot")) {
            auto a = r_.numbers<3>(*v, pm.path("robot"));
            if (a)
              p.robot_m = *a;
            else
              ok = false;
          }
          pm.finish();
          if (ok) c.point_pairs.push_back(p);
        }
        const std::size_t n = pairs->items.size();
        const bool four = c.method == CalibrationMethod::four_point;
        if ((four && n != 4) || (!four && n < 4)) {
          r_.error(*pairs, path,
                   std::string("method ") + std::string(to_string(c.method)) + " needs " +
                       (four ? "exactly" : "at least") + " 4 point pairs, got " +
                       std::to_string(n));
        }
      }
    }
    m.finish();
  }

  void read_loop(MapReader& m, LoopConfig& l) {
    if (const Node* v = m.optional("period_s")) {
      set(l.period_s, r_.number_in(*v, m.path("period_s"), 1e-4, 1.0));
    }
    if (const Node* v = m.optional("priority")) {
      set(l.priority, r_.integer_in(*v, m.path("priority"), 0, 99));
    }
    if (const Node* v = m.optional("cpu")) set(l.cpu, r_.integer_in(*v, m.path("cpu"), -1, 1023));
    if (const Node* v = m.optional("lock_memory")) {
      set(l.lock_memory, r_.boolean(*v, m.path("lock_memory")));
    }
    if (const Node* v = m.optional("on_permission_denied")) {
      set(l.on_permission_denied,
          r_.choice<PermissionPolicy>(*v, m.path("on_permission_denied"), kPolicies));
    }
    if (const Node* v = m.optional("clock")) {
      clock_mark_ = v->mark;
      set(l.clock, r_.choice<ClockMode>(*v, m.path("clock"), kClocks));
    }
    if (auto o = m.optional_map("overrun")) {
      if (const Node* v = o->optional("fault_after")) {
        set(l.overrun.fault_after, r_.integer_in(*v, o->path("fault_after"), 1, 1000000));
      }
      if (const Node* v = o->optional("window_cycles")) {
        if (auto w = r_.integer_in(*v, o->path("window_cycles"), 1, 100000000)) {
          if (*w < l.overrun.fault_after) {
            r_.error(
                *v, o->path("window_cycles"),
                "must be at least fault_after (" + std::to_string(l.overrun.fault_after) + ")");
          } else {
            l.overrun.window_cycles = static_cast<int>(*w);
          }
        }
      }
      o->finish();
    }
    m.finish();
  }

  void read_backend(MapReader& m, BackendConfig& b) {
    if (const Node* v = m.required("type")) {
      set(b.type, r_.choice<BackendType>(*v, m.path("type"), kBackends));
    }
    // Only the keys of the chosen type are known; others are reported as unknown.
    auto can_keys = [&] {
      if (const Node* v = m.optional("silent_cycles")) {
        silent_mark_ = v->mark;
        set(b.silent_cycles, r_.integer_in(*v, m.path("silent_cycles"), 1, 1000));
      }
      if (const Node* v = m.optional("reply_timeout_s")) {
        reply_timeout_mark_ = v->mark;
        set(b.reply_timeout_s, r_.number_above(*v, m.path("reply_timeout_s"), 0.0, 1.0));
      }
      if (const Node* v = m.optional("bitrate_bit_s")) {
        set(b.bitrate_bit_s, r_.number_in(*v, m.path("bitrate_bit_s"), 1e4, 1e6));
      }
      if (const Node* v = m.optional("record_candump")) {
        set(b.record_candump, r_.string(*v, m.path("record_candump")));
      }
    };
    switch (b.type) {
      case BackendType::loopback:
        if (const Node* v = m.optional("bus")) {
          set(b.loopback_bus, r_.string(*v, m.path("bus")));
          check_ifname(*v, m.path("bus"), b.loopback_bus);
        }
        if (const Node* v = m.optional("sim_substep_s")) {
          set(b.sim_substep_s, r_.number_above(*v, m.path("sim_substep_s"), 0.0, 0.01));
        }
        if (const Node* v = m.optional("sim_faults")) read_sim_faults(*v, b.sim_faults);
        can_keys();
        break;
      case BackendType::socketcan:
        if (const Node* v = m.required("interface")) {
          set(b.socketcan_interface, r_.string(*v, m.path("interface")));
          check_ifname(*v, m.path("interface"), b.socketcan_interface);
        }
        can_keys();
        break;
      case BackendType::nao:
        if (const Node* v = m.required("interface")) {
          set(b.nao_interface, r_.choice<NaoInterface>(*v, m.path("interface"), kNaoInterfaces));
        }
        if (const Node* v = m.optional("lola_socket")) {
          set(b.lola_socket, r_.string(*v, m.path("lola_socket")));
          if (b.lola_socket.empty() || b.lola_socket.size() > 107) {
            r_.error(*v, m.path("lola_socket"), "a Unix socket path is 1 to 107 bytes");
          }
        }
        read_nao(m, b.nao);
        break;
      case BackendType::mock:
        if (auto mm = m.optional_map("mock")) read_mock(*mm, b.mock);
        break;
    }
    m.finish();
  }

  void read_nao(MapReader& m, NaoBackendConfig& k) {
    if (const Node* v = m.optional("stiffness_ramp_s")) {
      set(k.stiffness_ramp_s, r_.number_in(*v, m.path("stiffness_ramp_s"), 0.0, 10.0));
    }
    if (const Node* v = m.optional("missed_packets_fault")) {
      silent_mark_ = v->mark;
      if (auto x = r_.integer_in(*v, m.path("missed_packets_fault"), 1, 1000)) {
        k.missed_packets_fault = static_cast<int>(*x);
      }
    }
    if (const Node* v = m.optional("connect_timeout_s")) {
      set(k.connect_timeout_s, r_.number_in(*v, m.path("connect_timeout_s"), 0.0, 600.0));
    }
    if (const Node* v = m.optional("other_joints")) {
      const std::string path = m.path("other_joints");
      if (v->kind != NodeKind::mapping) {
        r_.error(*v, path, "expected a mapping of NAO joint names to stiffness 0..1");
      } else {
        for (const auto& [key, value] : v->entries) {
          const std::string kp = path + "." + key->text;
          auto s = r_.number_in(*value, kp, 0.0, 1.0);
          if (!s) continue;
          bool known = false;
          for (std::string_view n : kNaoJoints) known = known || n == key->text;
          if (!known) {
            r_.error(*key, kp, "not a NAO joint (LoLA's 25 names, e.g. HeadYaw, LShoulderPitch)");
            continue;
          }
          k.other_joints.emplace_back(key->text, *s);
        }
      }
    }
    if (auto d = m.optional_map("dcm")) {
      if (const Node* v = d->optional("link")) {
        set(k.dcm_link, r_.choice<DcmLink>(*v, d->path("link"), kDcmLinks));
      }
      if (auto f = d->optional_map("fake")) {
        if (const Node* v = f->optional("lag_s")) {
          set(k.dcm_fake_lag_s, r_.number_above(*v, f->path("lag_s"), 0.0, 1.0));
        }
        if (const Node* v = f->optional("delay_cycles")) {
          if (auto x = r_.integer_in(*v, f->path("delay_cycles"), 0, 7)) {
            k.dcm_fake_delay_cycles = static_cast<int>(*x);
          }
        }
        f->finish();
      }
      d->finish();
    }
  }

  void read_sim_faults(const Node& list, std::vector<SimFaultConfig>& out) {
    if (!r_.list(list, "backend.sim_faults")) return;
    for (std::size_t i = 0; i < list.items.size(); ++i) {
      const Node& item = *list.items[i];
      MapReader m(r_, item, Reader::item_path("backend.sim_faults", i), item.mark);
      if (!m.valid()) continue;
      SimFaultConfig f;
      f.mark = item.mark;
      if (const Node* v = m.required("kind")) {
        set(f.kind, r_.choice<SimFaultKind>(*v, m.path("kind"), kSimFaults));
      }
      if (const Node* v = m.optional("joint")) set(f.joint, r_.string(*v, m.path("joint")));
      if (const Node* v = m.optional("after_frames")) {
        if (auto x = r_.integer_in(*v, m.path("after_frames"), 0, 1'000'000'000)) {
          f.after_frames = static_cast<std::uint64_t>(*x);
        }
      }
      if (const Node* v = m.optional("delay_s")) {
        set(f.delay_s, r_.number_in(*v, m.path("delay_s"), 0.0, 60.0));
      }
      if (const Node* v = m.optional("offset_rad")) {
        set(f.offset_rad, r_.number_in(*v, m.path("offset_rad"), -10.0, 10.0));
      }
      m.finish();
      out.push_back(std::move(f));
    }
  }

  void read_mock(MapReader& m, MockBackendConfig& k) {
    if (const Node* v = m.optional("command_interface")) {
      set(k.position_interface, r_.choice<bool>(*v, m.path("command_interface"), kMockInterfaces));
    }
    if (const Node* v = m.optional("pacing")) {
      set(k.hardware_pacing, r_.choice<bool>(*v, m.path("pacing"), kMockPacings));
    }
    auto seconds = [&](const char* key, double& out, double lo, double hi) {
      if (const Node* v = m.optional(key)) set(out, r_.number_in(*v, m.path(key), lo, hi));
    };
    auto cycle = [&](const char* key, int& out, std::int64_t lo) {
      if (const Node* v = m.optional(key)) {
        if (auto x = r_.integer_in(*v, m.path(key), lo, 100'000'000)) out = static_cast<int>(*x);
      }
    };
    seconds("tick_s", k.tick_s, 1e-4, 1.0);
    seconds("tick_jitter_s", k.tick_jitter_s, 0.0, 0.1);
    seconds("write_delay_s", k.write_delay_s, 0.0, 1.0);
    cycle("delay_from_cycle", k.delay_from_cycle, 0);
    cycle("delay_cycles", k.delay_cycles, 0);
    cycle("drop_from_cycle", k.drop_from_cycle, -1);
    cycle("drop_cycles", k.drop_cycles, 1);
    cycle("drop_every", k.drop_every, 0);
    cycle("read_fault_at_cycle", k.read_fault_at_cycle, -1);
    cycle("write_fault_at_cycle", k.write_fault_at_cycle, -1);
    if (const Node* v = m.optional("fail_activate")) {
      set(k.fail_activate, r_.boolean(*v, m.path("fail_activate")));
    }
    if (const Node* v = m.optional("fail_deactivate")) {
      set(k.fail_deactivate, r_.boolean(*v, m.path("fail_deactivate")));
    }
    if (k.tick_jitter_s >= k.tick_s / 2) {
      diag_.error(m.key_mark("tick_jitter_s"),
                  m.path("tick_jitter_s") + ": must be less than half of tick_s");
    }
    m.finish();
  }

  // Linux interface names are 1 to 15 characters (IFNAMSIZ - 1), no '/' or white space.
  void check_ifname(const Node& v, const std::string& path, const std::string& name) {
    const bool bad_char = name.find_first_of("/ \t:") != std::string::npos;
    if (name.empty() || name.size() > 15 || bad_char) {
      r_.error(v, path,
               "'" + name +
                   "' is not a network interface name (1 to 15 characters, "
                   "no '/', ':' or spaces)");
    }
  }

  void read_tool(MapReader& m, ToolConfig& t) {
    if (const Node* v = m.optional("pen_offset_m")) {
      if (auto a = r_.numbers<3>(*v, m.path("pen_offset_m"))) {
        bool ok = true;
        for (double x : *a) ok = ok && std::abs(x) <= 0.5;
        if (!ok) {
          r_.error(*v, m.path("pen_offset_m"), "a pen offset over 0.5 m is not a pen");
        } else {
          t.pen_offset_m = *a;
        }
      }
    }
    m.finish();
  }

  void read_motion(MapReader& m, MotionConfig& c) {
    // Closed ranges with a lower bound: a speed near 0 would make the path's duration (and
    // the number of samples the preflight checks) explode.
    auto within = [&](std::string_view key, double& out, double lo, double hi) {
      if (const Node* v = m.optional(key)) set(out, r_.number_in(*v, m.path(key), lo, hi));
    };
    within("draw_speed_m_s", c.draw_speed_m_s, 1e-3, 10.0);
    within("draw_accel_m_s2", c.draw_accel_m_s2, 1e-2, 100.0);
    within("travel_speed_m_s", c.travel_speed_m_s, 1e-3, 10.0);
    within("travel_accel_m_s2", c.travel_accel_m_s2, 1e-2, 100.0);
    within("junction_deviation_m", c.junction_deviation_m, 1e-6, 0.1);
    within("approach_speed_fraction", c.approach_speed_fraction, 0.01, 1.0);
    m.finish();
  }

  void read_safety(MapReader& m, SafetyConfig& c) {
    if (const Node* v = m.optional("tracking_error_rad")) {
      set(c.tracking_error_rad, r_.number_above(*v, m.path("tracking_error_rad"), 0.0, 10.0));
    }
    if (const Node* v = m.optional("limit_margin_rad")) {
      set(c.limit_margin_rad, r_.number_in(*v, m.path("limit_margin_rad"), 0.0, 1.0));
    }
    if (const Node* v = m.optional("feedback_timeout_cycles")) {
      feedback_mark_ = v->mark;
      set(c.feedback_timeout_cycles,
          r_.integer_in(*v, m.path("feedback_timeout_cycles"), 1, 100000));
    }
    if (const Node* v = m.optional("stop_lift_s")) {
      set(c.stop_lift_s, r_.number_in(*v, m.path("stop_lift_s"), 0.0, 60.0));
    }
    if (const Node* v = m.optional("stop_hold_s")) {
      set(c.stop_hold_s, r_.number_in(*v, m.path("stop_hold_s"), 0.0, 60.0));
    }
    m.finish();
  }

  // Checks that need more than one value; runs only on an otherwise valid file.
  void check_whole(RobotConfig& cfg) {
    // Joint names and chain order of the NAO models.
    const auto& all = kNaoRightArmJoints;
    const bool reduced = cfg.arm.model != ArmModel::nao_right_arm_5dof;
    const bool three = reduced && cfg.joints.size() == kDrivenJoints.size();
    std::span<const std::string_view> names = three
                                                  ? std::span<const std::string_view>(kDrivenJoints)
                                                  : std::span<const std::string_view>(all);
    if (cfg.joints.size() != names.size()) {
      diag_.error(cfg.joints.front().mark,
                  "joints: the NAO right-arm models need the five joints " + joined(all) +
                      (reduced ? " (or, for the reduced models, only the three driven ones " +
                                     joined(kDrivenJoints) + ")"
                               : std::string()) +
                      ", got " + std::to_string(cfg.joints.size()));
      return;
    }
    for (std::size_t i = 0; i < names.size(); ++i) {
      const JointConfig& j = cfg.joints[i];
      if (j.name != names[i]) {
        diag_.error(j.mark, Reader::item_path("joints", i) + ".name: expected '" +
                                std::string(names[i]) + "' here (chain order is " + joined(names) +
                                "), got '" + j.name + "'");
      }
    }
    if (!diag_.ok()) return;
    {
      // Every NAO model draws with the closed-form IK of the reduced chain: it drives pitch,
      // roll and elbow roll; the other two are held (the 5-DOF model differs in FK only).
      for (std::size_t i = 0; i < names.size(); ++i) {
        const JointConfig& j = cfg.joints[i];
        const bool held = j.name == "RElbowYaw" || j.name == "RWristYaw";
        const std::string path = Reader::item_path("joints", i);
        if (held && !j.hold_rad) {
          diag_.error(j.mark, path + ": " + j.name + " is not driven by model " +
                                  std::string(to_string(cfg.arm.model)) + "; give its hold_rad");
        } else if (!held && j.hold_rad) {
          diag_.error(j.mark, path + ": " + j.name + " is driven by model " +
                                  std::string(to_string(cfg.arm.model)) +
                                  "; it cannot have a hold_rad");
        } else if (j.name == "RElbowYaw" && *j.hold_rad != 0.0) {
          diag_.error(j.mark, path +
                                  ".hold_rad: the reduced model is exact only with RElbowYaw "
                                  "held at 0 (its axes are parallel only there)");
        }
      }
    }
    // CAN ids are how frames find their actuator: required and unique on CAN backends.
    const bool can =
        cfg.backend.type == BackendType::loopback || cfg.backend.type == BackendType::socketcan;
    for (std::size_t i = 0; i < cfg.joints.size() && can; ++i) {
      const JointConfig& j = cfg.joints[i];
      const std::string path = Reader::item_path("joints", i);
      if (!j.can_id) {
        diag_.error(j.mark, path + ": backend " + std::string(to_string(cfg.backend.type)) +
                                " needs a can_id for every joint");
        continue;
      }
      for (std::size_t k = 0; k < i; ++k) {
        if (cfg.joints[k].can_id == j.can_id) {
          diag_.error(j.mark, path + ".can_id: " + std::to_string(*j.can_id) +
                                  " is already the id of " + cfg.joints[k].name);
        }
      }
      check_actuator(cfg, j, path);
    }
    check_supervision(cfg, can);
    for (std::size_t i = 0; i < cfg.backend.sim_faults.size(); ++i) {
      const SimFaultConfig& f = cfg.backend.sim_faults[i];
      const std::string path = Reader::item_path("backend.sim_faults", i);
      const bool bus = f.kind == SimFaultKind::bus_off;
      bool known = false;
      for (const JointConfig& j : cfg.joints) known = known || j.name == f.joint;
      if (bus && !f.joint.empty()) {
        diag_.error(f.mark, path + ".joint: bus_off affects the whole bus, not one joint");
      } else if (!bus && !known) {
        diag_.error(f.mark, path + ".joint: " +
                                (f.joint.empty() ? std::string("this kind needs the joint")
                                                 : "no joint named '" + f.joint + "'"));
      }
    }
    // Clock modes must fit the backend.
    const bool mock = cfg.backend.type == BackendType::mock;
    const bool dcm_fake = cfg.backend.type == BackendType::nao &&
                          cfg.backend.nao_interface == NaoInterface::dcm &&
                          cfg.backend.nao.dcm_link == DcmLink::fake;
    if (cfg.loop.clock == ClockMode::virtual_clock &&
        !(cfg.backend.type == BackendType::loopback && cfg.backend.loopback_bus == "inprocess") &&
        !mock && !dcm_fake) {
      diag_.error(clock_mark_,
                  "loop.clock: 'virtual' needs a simulation in this process: the loopback backend "
                  "on the in-process bus, the mock backend, or nao/dcm with the DCM fake");
    }
    if (cfg.loop.clock == ClockMode::backend && cfg.backend.type != BackendType::nao &&
        !(mock && cfg.backend.mock.hardware_pacing)) {
      diag_.error(clock_mark_,
                  "loop.clock: 'backend' needs a backend that ticks the loop (nao, or mock with "
                  "pacing: hardware)");
    }
  }

  // Every supervisor check must be reachable, and the reply slots must fit in a cycle.
  void check_supervision(const RobotConfig& cfg, bool can) {
    const int feedback = cfg.safety.feedback_timeout_cycles;
    const bool nao = cfg.backend.type == BackendType::nao;
    if (can || nao) {
      const int backend = can ? cfg.backend.silent_cycles : cfg.backend.nao.missed_packets_fault;
      const char* key = can ? "backend.silent_cycles" : "backend.missed_packets_fault";
      if (feedback >= backend) {
        diag_.error(feedback_mark_, "safety.feedback_timeout_cycles (" + std::to_string(feedback) +
                                        ") must be below " + key + " (" + std::to_string(backend) +
                                        "): otherwise the backend's fault always comes first "
                                        "and the supervisor's feedback timeout can never fire");
      }
    }
    if (!can) return;
    // Joints sharing a reply id are polled in successive slots, each waiting up to
    // reply_timeout_s: together at most 80 % of the period, the rest for the cycle's work.
    std::size_t slots = 0;
    std::string shared;
    for (const JointConfig& a : cfg.joints) {
      std::size_t n = 0;
      std::string names;
      for (const JointConfig& b : cfg.joints) {
        if (b.can_reply_id.value_or(0) != a.can_reply_id.value_or(0)) continue;
        ++n;
        if (!names.empty()) names += ", ";
        names += b.name;
      }
      if (n > slots) {
        slots = n;
        shared = names + " share reply id " + std::to_string(a.can_reply_id.value_or(0));
      }
    }
    const double busy = static_cast<double>(slots) * cfg.backend.reply_timeout_s;
    if (busy > 0.8 * cfg.loop.period_s + 1e-12) {
      char b[200];
      std::snprintf(b, sizeof b,
                    ": %zu reply slots x %g s = %g ms do not fit in 80 %% of the %g ms loop period",
                    slots, cfg.backend.reply_timeout_s, busy * 1e3, cfg.loop.period_s * 1e3);
      diag_.error(reply_timeout_mark_,
                  "backend.reply_timeout_s" + std::string(b) + " (" + shared + ")");
    }
  }

  // A CAN joint needs its actuator's ranges, and they must carry what the joint will ask:
  // its whole range of motion, its speed limit and the PID's largest effort.
  void check_actuator(const RobotConfig& cfg, const JointConfig& j, const std::string& path) {
    if (!j.actuator) {
      diag_.error(j.mark, path + ": backend " + std::string(to_string(cfg.backend.type)) +
                              " needs the joint's 'actuator' (MIT variant and ranges)");
      return;
    }
    if (cfg.backend.type == BackendType::loopback && !j.sim) {
      diag_.error(j.mark, path + ": backend loopback simulates every joint; give its 'sim' block");
    }
    const ActuatorConfig& a = *j.actuator;
    const double k = j.gear_ratio;
    const double p_lo = j.offset_rad + j.direction * k * (j.direction > 0 ? j.min_rad : j.max_rad);
    const double p_hi = j.offset_rad + j.direction * k * (j.direction > 0 ? j.max_rad : j.min_rad);
    auto fmt = [](double x) {
      char b[32];
      std::snprintf(b, sizeof b, "%.4g", x);
      return std::string(b);
    };
    if (p_lo <= a.position_rad[0] || p_hi >= a.position_rad[1]) {
      diag_.error(j.mark, path +
                              ".actuator.position_rad: the joint's limits map to actuator "
                              "angles [" +
                              fmt(p_lo) + ", " + fmt(p_hi) + "] rad, which the range [" +
                              fmt(a.position_rad[0]) + ", " + fmt(a.position_rad[1]) +
                              "] does not contain");
    }
    const double v = j.max_speed_rad_s * k;
    if (v > a.velocity_rad_s[1] || -v < a.velocity_rad_s[0]) {
      diag_.error(j.mark, path + ".actuator.velocity_rad_s: max_speed_rad_s maps to ±" + fmt(v) +
                              " rad/s at the actuator, outside its range");
    }
    const double t = j.pid.output_limit / k;
    if (t > a.torque_nm[1] || -t < a.torque_nm[0]) {
      diag_.error(j.mark, path + ".actuator.torque_nm: pid.output_limit maps to ±" + fmt(t) +
                              " N·m at the actuator, outside its range");
    }
  }

  template <class Names>
  static std::string joined(const Names& names) {
    std::string s;
    for (auto n : names) {
      if (!s.empty()) s += ", ";
      s += n;
    }
    return s;
  }

  Diagnostics& diag_;
  Reader r_;
  Mark clock_mark_{1, 1};  // where loop.clock was given
  // Where these were given (else the top of the file), for the cross-checks.
  Mark feedback_mark_{1, 1}, silent_mark_{1, 1}, reply_timeout_mark_{1, 1};
};

}  // namespace

std::optional<RobotConfig> parse_robot_config(std::string_view yaml_text, Diagnostics& diag) {
  auto doc = Document::parse(yaml_text, diag);
  if (!doc) return std::nullopt;
  return Loader(diag).run(*doc);
}

std::optional<RobotConfig> load_robot_config(const std::string& path, Diagnostics& diag) {
  auto doc = Document::load(path, diag);
  if (!doc) return std::nullopt;
  return Loader(diag).run(*doc);
}

}  // namespace sketchbot::config
