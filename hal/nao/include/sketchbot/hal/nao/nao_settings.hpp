// The NAO backends' settings, read from a set-up file (docs/nao.md, docs/config-format.md):
//   interface             dcm (NAO V4/V5) | lola (NAO V6), required
//   lola_socket           LoLA's Unix socket (default /tmp/robocup)
//   stiffness_ramp_s      stiffness ramps on activate and deactivate
//   missed_packets_fault  LoLA packets / DCM cycles missed in a row that make a fault
//   connect_timeout_s     LoLA: how long activate() waits for the socket
//   other_joints          {NaoJointName: stiffness} held at their start position; the rest limp
//   dcm: {link: fake | naoqi, fake: {lag_s, delay_cycles, table_offset_m, presses}}
// The set-up's joints must be the NAO's right-arm joints of their places in the chain (the
// model's roles, kinematics/model_types.hpp), by their NAO names. Start-up code.
#pragma once

#include "sketchbot/config/setup_reader.hpp"
#include "sketchbot/hal/nao/buttons.hpp"
#include "sketchbot/hal/nao/dcm_backend.hpp"
#include "sketchbot/hal/nao/lola_backend.hpp"

namespace sketchbot::hal::nao {

enum class Interface { dcm, lola };
/// The DCM behind the DCM backend: the in-process fake (hal/nao/sim/), or NAOqi's own.
enum class DcmLinkKind { fake, naoqi };

struct DcmFakeSettings {
  double lag_s = 0.02;   ///< the fake's servo time constant
  int delay_cycles = 1;  ///< the fake's command → motion delay
  /// Scripted presses of the robot's buttons (presses: ["head-front@12.5", "chest@3:2.5"]).
  std::vector<ButtonPress> presses;
  /// The fake's table this much higher than table.drawing_height_m says (what a touch-off
  /// finds; tests).
  double table_offset_m = 0;
};

struct NaoSettings {
  Interface interface = Interface::dcm;
  LolaOptions lola;  ///< interface lola
  DcmOptions dcm;    ///< interface dcm
  DcmLinkKind link = DcmLinkKind::fake;
  DcmFakeSettings fake;
};

std::string_view to_string(Interface i) noexcept;

/// The NAO backends' settings; errors go to the setup's diagnostics.
NaoSettings read_nao_settings(config::SetupReader& setup);

}  // namespace sketchbot::hal::nao
