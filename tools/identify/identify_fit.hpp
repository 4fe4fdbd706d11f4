// The fits of `sketch-calibrate identify` (docs/sketchd.md, "Identifying the servos"): what a
// recorded excitation says about a joint. Pure functions on sampled records, no I/O; offline
// code (they allocate).
//
//   effort joints   τ = J·q̈ + b·q̇ + c·sgn(q̇) + g·sin(q − q_g)   (least squares on the measured
//                   torque, the positions low-passed forward and backward before they are
//                   differentiated, so the derivatives carry no phase lag)
//   position servos q[k] = a1·q[k−1] + a2·q[k−2] + b0·u[k−d] + b1·u[k−d−1] + e   (ARX, the delay
//                   d that explains the record best); its time constant, its DC gain and the
//                   lag it puts on a ramp (the DC group delay)
//   servo gain      the steady offset under the arm's weight, held from above and from below:
//                   the mean is the weight's (k = τ_g / offset), the half difference friction's
//   the lead        the tracking RMS at each tried lead, and the minimum of a parabola
//                   through the best and its neighbours
#pragma once

#include <string>
#include <vector>

namespace sketchbot::tools::identify {

/// `x` low-passed by a second-order Butterworth filter run forward and then backward (zero
/// phase), the ends padded with their own values. `cutoff_hz` below half the sample rate.
std::vector<double> zero_phase_lowpass(const std::vector<double>& x, double period_s,
                                       double cutoff_hz);

/// The model an effort joint's record gives, and how well it explains the record.
struct EffortFit {
  double inertia_kg_m2 = 0;
  double viscous_nm_s_rad = 0;
  double coulomb_nm = 0;
  /// The weight's amplitude g and its zero q_g (−g·sin(q − q_g) pulls the joint), fitted
  /// only when `gravity` was asked for; otherwise `bias_nm` is a steady torque the record
  /// carries that no term of the model explains (a weight the set-up does not know of).
  double gravity_nm = 0;
  double gravity_zero_rad = 0;
  double bias_nm = 0;
  double residual_rms_nm = 0;    ///< the measured torque less the model's
  double torque_rms_nm = 0;      ///< the measured torque about its mean
  double r2 = 0;                 ///< 1 − residual² / variance
  double torque_age_cycles = 0;  ///< + : a torque reading is older than its position's
  int samples = 0;
  std::string note;  ///< "" or why a term was dropped (a negative fit held at 0)
};

struct EffortFitOptions {
  double cutoff_hz = 8;       ///< the low-pass before differentiation
  double blend_rad_s = 0.01;  ///< sgn(q̇) blended in linearly below this (as the controller does)
  bool gravity = false;       ///< fit g with its zero fixed at gravity_zero_rad
  double gravity_zero_rad = 0;
  int trim = 25;  ///< samples left out at each end (the filter's start-up)
  /// The torque readings' age against the positions' is searched over ±this (in periods, in
  /// quarter steps): the age that explains the record best is the fit's `torque_age_cycles`.
  double max_age_cycles = 2;
  /// An actuator's own impedance law (MIT: kp, kd at the joint): a torque reading is the
  /// torque at that instant, the end of the cycle its command acted over (the reply to the
  /// next command carries the state before that acts), and over the cycle the law changed it
  /// by −(kp·q̇ + kd·q̈)·T: the fit takes the cycle's mean, the reading plus half of that.
  /// 0, 0: a torque held over the cycle (a drive given a torque target).
  double law_kp = 0, law_kd = 0;
};

/// The effort joint's model from its positions `q` and measured torques `tau`, one sample a
/// period. Needs at least 4·trim samples that move; throws std::invalid_argument otherwise.
EffortFit fit_effort(const std::vector<double>& q, const std::vector<double>& tau, double period_s,
                     const EffortFitOptions& o);

/// A position servo's discrete model from commanded `u` and measured `q`.
struct ServoFit {
  int delay_cycles = 0;  ///< d
  double a1 = 0, a2 = 0, b0 = 0, b1 = 0, offset = 0;
  double time_constant_s = 0;  ///< of the slower pole (−T / ln |p|)
  double dc_gain = 0;          ///< (b0 + b1) / (1 − a1 − a2)
  double ramp_lag_s = 0;       ///< the DC group delay: how far a ramp's answer runs behind it
  double residual_rms_rad = 0;
  double motion_rms_rad = 0;  ///< q about its mean
  int samples = 0;
};

/// The best of the delays 0..max_delay. Throws std::invalid_argument on a record too short
/// or without motion.
ServoFit fit_servo(const std::vector<double>& u, const std::vector<double>& q, double period_s,
                   int max_delay);

/// The servo gain from holds approached from above (offset_above = q − u, settled) and
/// below, under the weight's torque `gravity_nm` (+ turns the joint positive): the servo
/// answers q − u = τ/k, friction shifting it by ±c/k. `ok` false when the weight is too small
/// to say (|τ| < min_torque_nm) or the offsets disagree in sign with it.
struct GainFit {
  bool ok = false;
  double gain_nm_rad = 0;
  double coulomb_nm = 0;
  double offset_rad = 0;  ///< the mean offset, the weight's
  std::string why;
};
GainFit fit_servo_gain(double offset_above_rad, double offset_below_rad, double gravity_nm,
                       double min_torque_nm);

/// The lead with the least tracking RMS: `leads` ascending, `rms` at each. The minimum of the
/// parabola through the best and its two neighbours (the best itself at an end of the grid).
double best_lead(const std::vector<double>& leads, const std::vector<double>& rms);

/// The fastest motion a run of ever faster ones (`speed`, `accel` and `rms` at each, speed
/// ascending) tracks within `max_rms`: between the last within it and the first beyond,
/// linearly. `bounded` false when even the fastest was within (the figures are the fastest's,
/// a lower bound); 0, 0 when even the slowest was beyond.
struct SpeedLimit {
  double speed = 0, accel = 0;
  bool bounded = true;
};
SpeedLimit fastest_within(const std::vector<double>& speed, const std::vector<double>& accel,
                          const std::vector<double>& rms, double max_rms);

}  // namespace sketchbot::tools::identify
