// sketch-calibrate identify: the servos measured through the set-up's backend, with the pen
// well clear of the paper (docs/sketchd.md, "Identifying the servos").
#pragma once

#include <span>
#include <string>
#include <string_view>
#include <vector>

#include "identify/identify_fit.hpp"
#include "sketchbot/config/robot_config.hpp"
#include "sketchbot/core/result.hpp"

namespace sketchbot::tools {

/// Runs `sketch-calibrate identify` with the arguments after "identify"; the exit code.
int run_identify(std::span<const std::string_view> args);

namespace identify {

struct Options {
  std::string config_path;
  bool write = false, real = true;
  double amplitude_rad = 0.12;  ///< each joint's excitation, at most
  double chirp_s = 8;           ///< each joint's chirp
  double height_m = 0.03;       ///< the excitation's pose: this far above the paper's centre
  double min_height_m = 0.01;   ///< the pen tip never lower than this above the paper
  double max_lead_s = -1;       ///< the leads tried: 0 .. this in half periods (-1: 5 periods)
  double sweep_s = 3;           ///< each lead's run
  double max_error_mm = 0.3;    ///< the tracking RMS the fastest limits are stated for
};

struct SpeedPoint {
  double speed_m_s = 0, accel_m_s2 = 0, rms_mm = 0;
};

/// What identify found, for the report and --write.
struct Findings {
  bool effort = false, nao = false;
  /// The actuators run the impedance law themselves (MIT), so a torque reading is an instant
  /// of a torque the law changes over the cycle; false: the host's law, its torque held (CiA
  /// 402 CST).
  bool actuator_law = true;
  std::vector<int> joints;  ///< the excited (driven) joints' indices in the set-up
  std::vector<EffortFit> effort_fits;
  std::vector<ServoFit> servo_fits;
  std::vector<GainFit> gain_fits;  ///< NAO: per excited joint
  std::vector<double> leads, lead_rms_mm;
  double lead_s = 0;
  /// The motion at the lead found, faster and slower: its peak tip speed (m/s) and
  /// acceleration (m/s²), and the tracking RMS (mm).
  std::vector<SpeedPoint> scan;
  // The set-up's values before (NAO: chain order; empty without a gravity feed-forward).
  std::vector<double> gains_before, friction_before;
  double lead_before = 0;
};

/// The set-up file's text with what was found written in: effort joints' `model:` lines and
/// `feedforward:` (its lead); NAO: `backend.command_latency_s`, the servo gains and the
/// gears' friction; other
/// position backends: the feed-forward lead. Fails naming what is missing.
Result<std::string> write_findings(const std::string& text, const config::RobotConfig& cfg,
                                   const Findings& f);

}  // namespace identify

}  // namespace sketchbot::tools
