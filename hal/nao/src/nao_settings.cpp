#include "sketchbot/hal/nao/nao_settings.hpp"

#include "sketchbot/hal/nao/buttons.hpp"
#include "sketchbot/kinematics/nao_geometry.hpp"

namespace sketchbot::hal::nao {
namespace {

using config::MapReader;
using config::Need;
using config::Node;
using config::Reader;

constexpr config::Choice<Interface> kInterfaces[] = {
    {"dcm", Interface::dcm},
    {"lola", Interface::lola},
};
constexpr config::Choice<DcmLinkKind> kDcmLinks[] = {
    {"fake", DcmLinkKind::fake},
    {"naoqi", DcmLinkKind::naoqi},
};

// Each joint must be the NAO joint of its place in the chain: the backend drives joints by name.
void check_chain_names(config::SetupReader& setup) {
  const config::RobotConfig& cfg = setup.config();
  const kinematics::JointLayout layout = cfg.layout();
  std::string order;
  std::vector<std::string_view> expected(cfg.joints.size());
  for (std::size_t c = 0; c < 5; ++c) {
    if (layout.chain[c] < 0) continue;
    expected[static_cast<std::size_t>(layout.chain[c])] = kinematics::nao::kRightArmJoints[c].name;
  }
  for (std::string_view n : expected) {
    if (!order.empty()) order += ", ";
    order += n;
  }
  for (std::size_t i = 0; i < cfg.joints.size(); ++i) {
    const config::JointConfig& j = cfg.joints[i];
    if (j.name == expected[i]) continue;
    setup.diag().error(j.mark, Reader::item_path("joints", i) + ".name: expected '" +
                                   std::string(expected[i]) + "' here (backend nao drives the " +
                                   "NAO's right arm; chain order is " + order + "), got '" +
                                   j.name + "'");
  }
}

void read_other_joints(config::SetupReader& setup, MapReader& b, NaoArmOptions& arm) {
  const Node* v = b.optional("other_joints");
  if (v == nullptr) return;
  Reader& r = setup.reader();
  const std::string path = b.path("other_joints");
  if (v->kind != config::NodeKind::mapping) {
    r.error(*v, path, "expected a mapping of NAO joint names to stiffness 0..1");
    return;
  }
  for (const auto& [key, value] : v->entries) {
    const std::string kp = path + "." + key->text;
    auto s = r.number_in(*value, kp, 0.0, 1.0);
    if (!s) continue;
    const int k = joint_index(key->text);
    if (k < 0) {
      r.error(*key, kp, "not a NAO joint (LoLA's 25 names, e.g. HeadYaw, LShoulderPitch)");
      continue;
    }
    if (setup.config().joint(key->text) != nullptr) {
      r.error(*key, kp, "the arm drives this joint; its stiffness is joints[].stiffness");
      continue;
    }
    arm.other_stiffness[static_cast<std::size_t>(k)] = *s;
  }
}

// backend.dcm.fake.presses: a list of "BUTTON@SECONDS[:HOLD]".
void read_presses(config::SetupReader& setup, const Node& list, std::vector<ButtonPress>& out) {
  Reader& r = setup.reader();
  const std::string path = "backend.dcm.fake.presses";
  if (!r.list(list, path)) return;
  for (std::size_t i = 0; i < list.items.size(); ++i) {
    const std::string at = Reader::item_path(path, i);
    auto s = r.string(*list.items[i], at);
    if (!s) continue;
    auto p = parse_press(*s);
    if (!p) {
      r.error(*list.items[i], at, p.error());
      continue;
    }
    out.push_back(*p);
  }
}

}  // namespace

std::string_view to_string(Interface i) noexcept {
  return i == Interface::dcm ? "dcm" : "lola";
}

NaoSettings read_nao_settings(config::SetupReader& setup) {
  NaoSettings s;
  const config::RobotConfig& cfg = setup.config();
  NaoArmOptions arm;
  for (std::size_t i = 0; i < cfg.joints.size() && i < kMaxJoints; ++i) {
    const config::JointConfig& j = cfg.joints[i];
    arm.joint_names.push_back(j.name);
    arm.min_rad[i] = j.min_rad;
    arm.max_rad[i] = j.max_rad;
    arm.stiffness[i] = j.stiffness;
  }
  arm.ramp_down_s = cfg.safety.stiffness_ramp_down_s;
  // The pen tip in the wrist frame: HandOffsetX plus the tool's offset.
  arm.tool_m = {0.05775 + cfg.tool.pen_offset_m[0], cfg.tool.pen_offset_m[1],
                cfg.tool.pen_offset_m[2]};
  arm.ramp_down_from = cfg.safety.fault_hold_stiffness;
  if (setup.diag().ok()) check_chain_names(setup);
  int missed = 5;
  if (MapReader* b = setup.backend()) {
    b->choice<Interface>("interface", s.interface, kInterfaces, Need::required);
    if (const Node* v = b->string("lola_socket", s.lola.socket_path)) {
      if (s.lola.socket_path.empty() || s.lola.socket_path.size() > 107) {
        setup.reader().error(*v, b->path("lola_socket"), "a Unix socket path is 1 to 107 bytes");
      }
    }
    b->number("stiffness_ramp_s", arm.ramp_s, 0.0, 10.0);
    b->integer("missed_packets_fault", missed, 1, 1000);
    b->number("connect_timeout_s", s.lola.connect_timeout_s, 0.0, 600.0);
    read_other_joints(setup, *b, arm);
    b->number("command_latency_s", arm.command_latency_s, 0.0, 0.1);
    if (const Node* v = b->optional("joint_offsets_rad")) {
      const std::string path = b->path("joint_offsets_rad");
      if (v->kind != config::NodeKind::mapping) {
        setup.reader().error(*v, path,
                             "expected a mapping of the set-up's joints to offsets (rad)");
      } else {
        for (const auto& [key, value] : v->entries) {
          const std::string kp = path + "." + key->text;
          const config::JointConfig* j = cfg.joint(key->text);
          if (j == nullptr) {
            setup.reader().error(*key, kp, "not a joint of this set-up");
            continue;
          }
          if (auto o = setup.reader().number_in(*value, kp, -0.2, 0.2)) {
            arm.offset_rad[static_cast<std::size_t>(j - cfg.joints.data())] = *o;
          }
        }
      }
    }
    if (auto g = b->optional_map("gravity_feedforward")) {
      arm.gravity_feedforward = true;
      if (const Node* v = g->required("servo_gain_nm_rad")) {
        if (auto k = setup.reader().numbers<kArmChain>(*v, g->path("servo_gain_nm_rad"))) {
          for (std::size_t c = 0; c < kArmChain; ++c) {
            if (!((*k)[c] > 0)) {
              setup.reader().error(*v, g->path("servo_gain_nm_rad"),
                                   "each gain (RShoulderPitch … RWristYaw) must be > 0");
              break;
            }
          }
          arm.servo_gain_nm_rad = *k;
        }
      }
      g->number("pen_mass_kg", arm.pen_mass_kg, 0.0, 0.2);
      if (const Node* v = g->optional("friction_nm")) {
        if (auto c = setup.reader().numbers<kArmChain>(*v, g->path("friction_nm"))) {
          for (std::size_t k = 0; k < kArmChain; ++k) {
            if (!((*c)[k] >= 0 && (*c)[k] <= 1.0)) {
              setup.reader().error(*v, g->path("friction_nm"),
                                   "each friction (RShoulderPitch … RWristYaw) is in [0, 1] N·m");
              break;
            }
          }
          arm.friction_nm = *c;
        }
      }
      g->finish();
    }
    if (auto d = b->optional_map("dcm")) {
      d->choice<DcmLinkKind>("link", s.link, kDcmLinks);
      if (auto f = d->optional_map("fake")) {
        f->number_above("lag_s", s.fake.lag_s, 0.0, 1.0);
        f->integer("delay_cycles", s.fake.delay_cycles, 0, 7);
        f->number("table_offset_m", s.fake.table_offset_m, -0.05, 0.05);
        if (const config::Node* p = f->optional("presses")) read_presses(setup, *p, s.fake.presses);
        f->finish();
      }
      d->finish();
    }
  }
  if (setup.diag().ok()) {
    config::check_feedback_timeout_below(setup.diag(), cfg, missed, "backend.missed_packets_fault");
  }
  s.lola.arm = arm;
  s.lola.missed_packets_fault = missed;
  s.dcm.arm = std::move(arm);
  s.dcm.missed_cycles_fault = missed;
  return s;
}

}  // namespace sketchbot::hal::nao
