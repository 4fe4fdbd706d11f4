// sketch-calibrate identify: each driven joint excited in turn by a chirp around a pose well
// above the paper, the record fitted (an effort joint's model, or a position servo's delay and
// time constant and, on a NAO, its gain against the arm's weight), then the lead swept with
// every driven joint moving at once and the least tracking error kept. The fits are printed
// with their residuals; --write puts them into the set-up as the teach-in does.
#include "identify/identify.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <stdexcept>
#include <variant>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "common/yaml_edit.hpp"
#include "identify/identify_rig.hpp"
#include "sketchbot/hal/nao/arm_gravity.hpp"
#include "sketchbot/rt/thread_settings.hpp"

namespace sketchbot::tools {

using identify::Findings;
using identify::Joints;
using identify::Options;
using identify::RefPoint;
using identify::Rig;

namespace {

constexpr const char* kHead =
    "usage: sketch-calibrate identify --config FILE [--write] [--amplitude RAD] [--chirp-s S]\n"
    "                                 [--height M] [--min-height M] [--max-lead S]\n"
    "                                 [--sweep-s S] [--clock real|virtual]\n"
    "\n"
    "Measures the servos instead of assuming them (docs/sketchd.md, \"Identifying the\n"
    "servos\"). The arm goes the way sketchd's approach goes to a pose --height above the\n"
    "drawing region's centre; each driven joint in turn follows a chirp (0.2 to 4 Hz, at most\n"
    "--amplitude, less where the pen tip would come within --min-height of the paper or a\n"
    "joint near its limit, and slower above 1.5 rad/s). Fitted from each record:\n"
    "  effort backends    the joint's model: inertia, viscous and Coulomb friction, the weight\n"
    "  position servos    the delay, the time constant, the DC gain and the lag on a ramp;\n"
    "                     on a NAO also the servo gain against the arm's weight (held from\n"
    "                     above and from below: the half difference is friction)\n"
    "Then every driven joint moves at once and the command's lead is swept from 0 to\n"
    "--max-lead in half periods: the one with the least pen-tip tracking RMS (a parabola\n"
    "through the best and its neighbours) is the lead. Each fit is printed with its residual;\n"
    "--write puts them into FILE (its other lines and comments kept): the joints' `model:` and\n"
    "`feedforward.lead_s`, or on a NAO `backend.command_latency_s` and the gravity\n"
    "feed-forward's servo gains. The arm returns to where it started.\n"
    "\n";

constexpr const char* kTail =
    "\n"
    "Exit codes: 0 identified, 1 a bad set-up, a backend failure, the pen too low or a failed\n"
    "fit (nothing written), 2 usage error, 3 stopped by SIGINT, SIGTERM, SIGHUP or SIGQUIT.\n";

extern "C" void on_identify_signal(int) {
  Rig::request_stop();
}

int parse_identify(std::span<const std::string_view> args, Options& o) {
  bool help = false;
  Flags flags(kHead, kTail);
  flags.add("--config", "FILE", "the robot set-up (its backend moves the arm)", text(o.config_path))
      .on("--write", "put what was found into FILE", o.write)
      .add("--amplitude", "RAD", "each joint's excitation at most (default 0.12)",
           number(o.amplitude_rad, 0.01, 0.5, "radians in [0.01, 0.5]"))
      .add("--chirp-s", "S", "each joint's chirp (default 8 s)",
           number(o.chirp_s, 2.0, 60.0, "seconds in [2, 60]"))
      .add("--height", "M", "the pose's height above the paper (default 0.03 m)",
           number(o.height_m, 0.005, 0.2, "metres in [0.005, 0.2]"))
      .add("--min-height", "M",
           "the pen tip stays this far above the paper, or identify stops (default 0.01 m)",
           number(o.min_height_m, 0.0, 0.1, "metres in [0, 0.1]"))
      .add("--max-lead", "S", "the largest lead tried (default 5 loop periods)",
           number(o.max_lead_s, 0.0, 0.2, "seconds in [0, 0.2]"))
      .add("--sweep-s", "S", "each lead's run (default 3 s)",
           number(o.sweep_s, 1.5, 30.0, "seconds in [1.5, 30]"))
      .add("--max-error", "MM",
           "the tracking RMS the fastest speed and acceleration are stated for (default 0.3)",
           number(o.max_error_mm, 0.01, 10.0, "millimetres in [0.01, 10]"))
      .add("--clock", "C", "real (default) or virtual (lock-step with a simulated backend)",
           choice(o.real, {{"real", true}, {"virtual", false}}, "real or virtual"))
      .on("-h, --help", "this text", help);
  if (const int rc = read_command_line(flags, {args.begin(), args.end()}, help, no_words,
                                       "sketch-calibrate identify");
      rc >= 0)
    return rc;
  if (o.config_path.empty()) {
    std::fprintf(stderr, "sketch-calibrate identify: --config FILE is required (see --help)\n");
    return 2;
  }
  return -1;
}

double envelope(double t, double duration) {
  const double ramp = std::min(0.5, duration / 4);
  const double x = std::min({1.0, t / ramp, (duration - t) / ramp});
  return x <= 0 ? 0.0 : 0.5 - 0.5 * std::cos(std::numbers::pi * x);
}

// The chirp's offset from the pose at t: 0.2 → 4 Hz, the amplitude capped to 1.5 rad/s.
double chirp(double t, double duration, double amplitude) {
  constexpr double f0 = 0.2, f1 = 4.0, vmax = 1.5;
  const double f = f0 + (f1 - f0) * t / duration;
  const double phase = 2 * std::numbers::pi * (f0 * t + 0.5 * (f1 - f0) * t * t / duration);
  const double a = std::min(amplitude, vmax / (2 * std::numbers::pi * f));
  return envelope(t, duration) * a * std::sin(phase);
}

// The lead sweep's motion of driven joint k: three sines, a different set per joint, their
// frequencies `scale` times these.
double multisine(double t, double duration, double amplitude, int k, double scale) {
  constexpr double f[3][3] = {{0.3, 0.7, 1.3}, {0.35, 0.8, 1.2}, {0.4, 0.9, 1.1}};
  double s = 0;
  for (int m = 0; m < 3; ++m)
    s += std::sin(2 * std::numbers::pi * scale * f[k % 3][m] * t + 1.3 * m + 0.7 * k) / 3;
  return envelope(t, duration) * amplitude * s;
}

// A reference's rates by central differences of the function itself (exact enough at 0.1 ms).
template <class F>
void rates(const F& f, double t, double& x, double& v, double& a) {
  constexpr double h = 1e-4;
  const double xm = f(t - h), xp = f(t + h);
  x = f(t);
  v = (xp - xm) / (2 * h);
  a = (xp - 2 * x + xm) / (h * h);
}

// The largest amplitude ≤ `want` at which joint i's swing keeps the tip above min_height +
// 5 mm and 0.02 rad inside the joint's limits.
double safe_amplitude(const Rig& rig, const config::RobotConfig& cfg, const Joints& pose, int i,
                      double want, double min_height) {
  for (double a = want; a >= 0.01; a *= 0.8) {
    const config::JointConfig& j = cfg.joints[static_cast<std::size_t>(i)];
    const double q0 = pose[static_cast<std::size_t>(i)];
    bool ok = q0 - a > j.min_rad + 0.02 && q0 + a < j.max_rad - 0.02;
    for (int s = -10; ok && s <= 10; ++s) {
      Joints q = pose;
      q[static_cast<std::size_t>(i)] = q0 + a * s / 10.0;
      ok = rig.height_m(q) >= min_height + 0.005;
    }
    if (ok) return a;
  }
  return 0;
}

// The way sketchd's approach goes to `pose` (the rest_via legs from the pose, backwards, when
// the set-up has a rest pose), and the way back (the legs forwards), ending at `home`.
std::vector<Joints> approach_legs(const config::RobotConfig& cfg, const Joints& home,
                                  const Joints& pose, bool back) {
  std::vector<Joints> legs;
  if (!cfg.safety.rest_pose_rad.empty()) {
    Joints cur = pose;  // as the controller's rest legs: from the pose, each via in turn
    for (const std::vector<double>& via : cfg.safety.rest_via_rad) {
      for (std::size_t i = 0; i < via.size() && i < cur.size(); ++i) {
        if (!std::isnan(via[i])) cur[i] = via[i];
      }
      legs.push_back(cur);
    }
  }
  if (!back) std::reverse(legs.begin(), legs.end());
  legs.push_back(back ? home : pose);
  return legs;
}

// One identify run's parts: the set-up, the arm, the pose and the excited joints.
struct Session {
  const Options& o;
  const config::RobotConfig& cfg;
  Rig& rig;
  Joints home{}, pose{};
  std::vector<int> driven;
  std::vector<double> amplitude;  ///< each driven joint's chirp
  // NAO: the pen and the tool point the weight's torque is computed with.
  double pen_kg = 0;
  std::array<double, 3> tool_m{};
};

std::vector<double> column(const std::vector<Joints>& rows, int i) {
  std::vector<double> c;
  c.reserve(rows.size());
  for (const Joints& r : rows) c.push_back(r[static_cast<std::size_t>(i)]);
  return c;
}

// Each driven joint's chirp, and the fit of its record.
std::string excite_joints(Session& ss, Findings& f) {
  const double T = ss.rig.period_s();
  for (std::size_t k = 0; k < ss.driven.size(); ++k) {
    const int i = ss.driven[k];
    const auto ui = static_cast<std::size_t>(i);
    const config::JointConfig& j = ss.cfg.joints[ui];
    const double a = ss.amplitude[k], D = ss.o.chirp_s;
    std::printf("  %s: a chirp of %.3f rad for %.0f s\n", j.name.c_str(), a, D);
    std::fflush(stdout);
    identify::Record rec;
    const std::string why = ss.rig.run(
        [&](double t, RefPoint& r) {
          r = RefPoint{};
          r.q = ss.pose;
          double x = 0, v = 0, acc = 0;
          rates([&](double s) { return chirp(s, D, a); }, t, x, v, acc);
          r.q[ui] += x;
          r.qd[ui] = v;
        },
        D, &rec);
    if (!why.empty()) return why;
    try {
      if (f.effort) {
        const std::vector<double> tau = column(rec.tau, i);
        if (std::all_of(tau.begin(), tau.end(), [](double x) { return x == 0; }))
          return "the backend reports no torque for " + j.name + ": an effort fit needs it";
        identify::EffortFitOptions eo;
        eo.blend_rad_s = ss.cfg.feedforward.coulomb_blend_rad_s;
        eo.gravity = j.model.gravity_nm != 0;
        eo.gravity_zero_rad = j.model.gravity_zero_rad;
        eo.law_kp = f.actuator_law ? j.impedance_kp : 0.0;
        eo.law_kd = f.actuator_law ? j.impedance_kd : 0.0;
        f.effort_fits.push_back(identify::fit_effort(column(rec.q, i), tau, T, eo));
      } else {
        f.servo_fits.push_back(identify::fit_servo(column(rec.u, i), column(rec.q, i), T, 8));
      }
    } catch (const std::invalid_argument& e) {
      return j.name + ": " + e.what();
    }
  }
  return "";
}

// NAO: each driven joint held at the pose, come to from above and from below; the offsets
// under the arm's weight give the servo gain.
std::string hold_against_weight(Session& ss, Findings& f) {
  const kinematics::JointLayout layout = ss.cfg.layout();
  for (const int i : ss.driven) {
    const auto ui = static_cast<std::size_t>(i);
    double offset[2] = {0, 0};
    Joints q_mean{};
    for (int side = 0; side < 2; ++side) {
      Joints away = ss.pose;
      away[ui] += side == 0 ? 0.05 : -0.05;
      if (std::string why = ss.rig.move_to(away); !why.empty()) return why;
      if (std::string why = ss.rig.move_to(ss.pose); !why.empty()) return why;
      identify::Record rec;
      const std::string why = ss.rig.run(
          [&](double, RefPoint& r) {
            r = RefPoint{};
            r.q = ss.pose;
          },
          1.2, &rec);
      if (!why.empty()) return why;
      const std::size_t from = rec.q.size() / 2;  // the last 0.6 s: settled
      double sum = 0;
      q_mean = Joints{};
      for (std::size_t n = from; n < rec.q.size(); ++n) {
        sum += rec.q[n][ui] - rec.u[n][ui];
        for (std::size_t m = 0; m < q_mean.size(); ++m) q_mean[m] += rec.q[n][m];
      }
      const auto count = static_cast<double>(rec.q.size() - from);
      for (double& x : q_mean) x /= count;
      offset[side] = sum / count;
    }
    // The weight's torque about the joint at where it settled.
    std::array<double, hal::nao::kArmChain> chain{};
    int c_of_i = -1;
    for (std::size_t c = 0; c < chain.size(); ++c) {
      const int idx = layout.chain[c];
      chain[c] = idx >= 0 ? q_mean[static_cast<std::size_t>(idx)] : 0.0;
      if (idx == i) c_of_i = static_cast<int>(c);
    }
    const auto tau = hal::nao::right_arm_gravity_nm(chain, ss.pen_kg, ss.tool_m);
    const double g = c_of_i >= 0 ? tau[static_cast<std::size_t>(c_of_i)] : 0.0;
    f.gain_fits.push_back(identify::fit_servo_gain(offset[0], offset[1], g, 0.05));
  }
  return "";
}

// NAO: the lead swept with the weight and the friction compensated as the backend will, with
// the gains just measured (the set-up's where the weight was too small to say).
void compensate_servos(Session& ss, const Findings& f) {
  if (f.gains_before.empty()) return;  // no gravity feed-forward: none in the sweep either
  Rig::ServoCompensation c;
  const kinematics::JointLayout layout = ss.cfg.layout();
  for (std::size_t k = 0; k < c.gain_nm_rad.size() && k < f.gains_before.size(); ++k) {
    c.gain_nm_rad[k] = f.gains_before[k];
    c.friction_nm[k] = f.friction_before[k];
    for (std::size_t j = 0; j < f.joints.size() && j < f.gain_fits.size(); ++j) {
      if (layout.chain[k] != f.joints[j] || !f.gain_fits[j].ok) continue;
      c.gain_nm_rad[k] = f.gain_fits[j].gain_nm_rad;
      c.friction_nm[k] = f.gain_fits[j].coulomb_nm;
    }
  }
  c.pen_kg = ss.pen_kg;
  c.tool_m = ss.tool_m;
  ss.rig.set_compensation(c);
}

// The lead: every driven joint moving at once, the command `lead` ahead, at each lead tried;
// the pen tip's tracking RMS against the reference.
// The sweep's motion: every driven joint at once, its frequencies `scale` times the base
// ones; on effort backends with the models' torque for it.
struct Motion {
  const Session& ss;
  bool effort = false;
  std::vector<config::JointConfig::Model> models;
  double blend = 0.01, duration = 3, scale = 1;

  void at(double t, RefPoint& r) const {
    r = RefPoint{};
    r.q = ss.pose;
    for (std::size_t k = 0; k < ss.driven.size(); ++k) {
      const auto i = static_cast<std::size_t>(ss.driven[k]);
      double x = 0, v = 0, a = 0;
      const double amp = 0.5 * ss.amplitude[k];
      rates([&](double s) { return multisine(s, duration, amp, static_cast<int>(k), scale); }, t, x,
            v, a);
      r.q[i] += x;
      r.qd[i] = v;
      const config::JointConfig::Model& m = models[i];
      if (effort)
        r.tau[i] = m.inertia_kg_m2 * a + m.viscous_nm_s_rad * v +
                   m.coulomb_nm * std::clamp(v / blend, -1.0, 1.0);
    }
  }
  // The pen tip's reference in the table frame.
  Eigen::Vector3d tip(double t) const {
    RefPoint r;
    at(t, r);
    return ss.rig.tip_table(r.q);
  }
};

// One run of the motion with the command `lead` ahead: the pen tip's tracking RMS (m) over
// its middle, about the error's mean (the steady part is the loop's integral's to take, not
// the lead's: the excitation runs without it), and the reference's peak tip speed and
// acceleration; "" or why it stopped.
std::string track(Session& ss, const Motion& m, double lead, double& rms, double& peak_v,
                  double& peak_a) {
  identify::Record rec;
  const std::string why =
      ss.rig.run([&](double t, RefPoint& r) { m.at(t + lead, r); }, m.duration, &rec);
  if (!why.empty()) return why;
  std::vector<Eigen::Vector3d> err;
  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  peak_v = peak_a = 0;
  constexpr double h = 1e-3;
  for (std::size_t c = 0; c < rec.t.size(); ++c) {
    const double t = rec.t[c];
    if (t < 0.5 || t > m.duration - 0.5) continue;
    const Eigen::Vector3d p0 = m.tip(t - h), p1 = m.tip(t), p2 = m.tip(t + h);
    err.push_back(ss.rig.tip_table(rec.q[c]) - p1);
    mean += err.back();
    peak_v = std::max(peak_v, (p2 - p0).norm() / (2 * h));
    peak_a = std::max(peak_a, (p2 - 2 * p1 + p0).norm() / (h * h));
  }
  if (err.empty()) return "a run too short to measure (--sweep-s)";
  mean /= static_cast<double>(err.size());
  double sq = 0;
  for (const Eigen::Vector3d& e : err) sq += (e - mean).squaredNorm();
  rms = std::sqrt(sq / static_cast<double>(err.size()));
  return "";
}

std::string sweep_lead(Session& ss, Findings& f) {
  const double T = ss.rig.period_s();
  const double max_lead = ss.o.max_lead_s >= 0 ? ss.o.max_lead_s : 5 * T;
  // The same motion at every lead; the models' torque for it on effort backends.
  Motion m{ss, f.effort, {}, 0.01, 3, 1};
  for (const config::JointConfig& j : ss.cfg.joints) m.models.push_back(j.model);
  for (std::size_t k = 0; k < ss.driven.size() && f.effort; ++k) {
    const identify::EffortFit& e = f.effort_fits[k];
    m.models[static_cast<std::size_t>(ss.driven[k])] = {
        e.inertia_kg_m2, e.viscous_nm_s_rad, e.coulomb_nm, e.gravity_nm, e.gravity_zero_rad};
  }
  ss.rig.set_models(m.models);
  m.blend = std::max(ss.cfg.feedforward.coulomb_blend_rad_s, 1e-6);
  m.duration = ss.o.sweep_s;
  std::printf("  the lead, every driven joint moving (%.0f s a lead):\n", m.duration);
  for (double lead = 0; lead <= max_lead + 1e-9; lead += T / 2) {
    double rms = 0, v = 0, a = 0;
    if (std::string why = track(ss, m, lead, rms, v, a); !why.empty()) return why;
    f.leads.push_back(lead);
    f.lead_rms_mm.push_back(rms * 1e3);
    std::printf("    lead %5.1f ms: tracking RMS %.3f mm\n", lead * 1e3, rms * 1e3);
    std::fflush(stdout);
  }
  f.lead_s = identify::best_lead(f.leads, f.lead_rms_mm);
  // The same motion faster and slower at that lead: how fast the arm can go and still track.
  std::printf("  at that lead (%.1f ms), faster and slower:\n", f.lead_s * 1e3);
  for (const double scale : {0.5, 1.0, 2.0, 3.0, 4.0}) {
    m.scale = scale;
    double rms = 0, v = 0, a = 0;
    if (std::string why = track(ss, m, f.lead_s, rms, v, a); !why.empty()) return why;
    f.scan.push_back({v, a, rms * 1e3});
    std::printf("    peak tip speed %5.1f mm/s, acceleration %5.2f m/s²: tracking RMS %.3f mm\n",
                v * 1e3, a, rms * 1e3);
    std::fflush(stdout);
  }
  return "";
}

// The fits, printed with their residuals and the set-up's values beside them.
void report(const Session& ss, const Findings& f) {
  std::printf("sketch-calibrate identify: the fits (the set-up's values in brackets)\n");
  const kinematics::JointLayout layout = ss.cfg.layout();
  for (std::size_t k = 0; k < ss.driven.size(); ++k) {
    const config::JointConfig& j = ss.cfg.joints[static_cast<std::size_t>(ss.driven[k])];
    const config::JointConfig::Model& m = j.model;
    if (f.effort) {
      const identify::EffortFit& e = f.effort_fits[k];
      std::printf("  %s: J %.4g kg·m² [%.4g], b %.4g N·m·s/rad [%.4g], c %.4g N·m [%.4g]",
                  j.name.c_str(), e.inertia_kg_m2, m.inertia_kg_m2, e.viscous_nm_s_rad,
                  m.viscous_nm_s_rad, e.coulomb_nm, m.coulomb_nm);
      if (m.gravity_nm != 0) {
        std::printf(", weight %.4g N·m [%.4g]", e.gravity_nm, m.gravity_nm);
      } else {
        std::printf(", a steady %.3g N·m no term explains", e.bias_nm);
      }
      std::printf(
          "\n      residual %.4g N·m RMS of %.4g N·m (R² %.3f, %d samples; the torque read "
          "%+.2f cycles from its position)%s%s\n",
          e.residual_rms_nm, e.torque_rms_nm, e.r2, e.samples, e.torque_age_cycles,
          e.note.empty() ? "" : "; ", e.note.c_str());
    } else {
      const identify::ServoFit& sf = f.servo_fits[k];
      std::printf(
          "  %s: delay %d cycles (%.1f ms), time constant %.1f ms, DC gain %.3f, lag on a ramp "
          "%.1f ms\n      residual %.3g mrad RMS of %.3g mrad of motion (%d samples)\n",
          j.name.c_str(), sf.delay_cycles, sf.delay_cycles * ss.rig.period_s() * 1e3,
          sf.time_constant_s * 1e3, sf.dc_gain, sf.ramp_lag_s * 1e3, sf.residual_rms_rad * 1e3,
          sf.motion_rms_rad * 1e3, sf.samples);
    }
    if (f.nao && k < f.gain_fits.size()) {
      const identify::GainFit& gf = f.gain_fits[k];
      std::size_t c = 0;
      while (c < layout.chain.size() && layout.chain[c] != ss.driven[k]) ++c;
      const double before = c < f.gains_before.size() ? f.gains_before[c] : 0.0;
      const double fr = c < f.friction_before.size() ? f.friction_before[c] : 0.0;
      if (gf.ok) {
        std::printf(
            "      servo gain %.3g N·m/rad [%.4g] (settles %.2f mrad under its weight), "
            "friction %.3g N·m [%.3g]\n",
            gf.gain_nm_rad, before, gf.offset_rad * 1e3, gf.coulomb_nm, fr);
      } else {
        std::printf("      servo gain: not measured here (%s) [%.4g kept]\n", gf.why.c_str(),
                    before);
      }
    }
  }
  const auto best = std::min_element(f.lead_rms_mm.begin(), f.lead_rms_mm.end());
  std::printf(
      "  lead %.1f ms [%.1f ms] (tracking RMS %.3f mm at the best lead tried, %.3f mm "
      "with none)\n",
      f.lead_s * 1e3, f.lead_before * 1e3, best == f.lead_rms_mm.end() ? 0.0 : *best,
      f.lead_rms_mm.empty() ? 0.0 : f.lead_rms_mm.front());
  std::vector<double> v, a, r;
  for (const identify::SpeedPoint& p : f.scan) {
    v.push_back(p.speed_m_s);
    a.push_back(p.accel_m_s2);
    r.push_back(p.rms_mm);
  }
  const identify::SpeedLimit l = identify::fastest_within(v, a, r, ss.o.max_error_mm);
  const config::MotionConfig& mc = ss.cfg.motion;
  if (l.speed <= 0) {
    std::printf("  the fastest within %.2f mm RMS: not even the slowest motion tried\n",
                ss.o.max_error_mm);
  } else {
    std::printf(
        "  the fastest within %.2f mm RMS (this motion, in the air): %s%.0f mm/s and "
        "%.2f m/s² at the pen tip's peak\n",
        ss.o.max_error_mm, l.bounded ? "" : "at least ", l.speed * 1e3, l.accel);
  }
  std::printf("  the set-up draws at %.0f mm/s and %.2f m/s², travels at %.0f mm/s and %.2f m/s²\n",
              mc.draw_speed_m_s * 1e3, mc.draw_accel_m_s2, mc.travel_speed_m_s * 1e3,
              mc.travel_accel_m_s2);
}

// The moves and records between activate and deactivate; "" or why not.
std::string identify_arm(Session& ss, Findings& f) {
  if (std::string why = ss.rig.first_read(); !why.empty()) return why;
  ss.home = ss.rig.last();
  // The pose: above the drawing region's centre, the held joints at their hold angles.
  const config::TableConfig& table = ss.cfg.table;
  auto g = motion::path_geometry(ss.cfg);
  if (!g) return g.error();
  const Eigen::Vector3d centre(0.5 * (table.x_min_m + table.x_max_m),
                               0.5 * (table.y_min_m + table.y_max_m),
                               table.drawing_height_m + ss.o.height_m);
  const kinematics::JointLayout layout = ss.cfg.layout();
  kinematics::DrivenJoints seed, d;
  for (int k = 0; k < 3; ++k)
    seed[k] = ss.home[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
  if (const auto st = motion::table_ik(*g, centre, seed, d); st != kinematics::IkStatus::ok)
    return "the pose above the region's centre has no IK solution: " +
           std::string(kinematics::message(st));
  ss.pose = ss.home;
  for (std::size_t i = 0; i < ss.cfg.joints.size(); ++i) {
    if (ss.cfg.joints[i].hold_rad) ss.pose[i] = *ss.cfg.joints[i].hold_rad;
  }
  for (int k = 0; k < 3; ++k) {
    const int i = layout.driven[static_cast<std::size_t>(k)];
    ss.pose[static_cast<std::size_t>(i)] = d[k];
    ss.driven.push_back(i);
  }
  for (const int i : ss.driven) {
    const double a =
        safe_amplitude(ss.rig, ss.cfg, ss.pose, i, ss.o.amplitude_rad, ss.o.min_height_m);
    if (a <= 0)
      return ss.cfg.joints[static_cast<std::size_t>(i)].name +
             " cannot swing 0.01 rad at the pose within its limits and clear of the paper";
    ss.amplitude.push_back(a);
  }
  f.joints = ss.driven;
  std::printf("sketch-calibrate identify: to the pose %.0f mm above the region's centre\n",
              ss.o.height_m * 1e3);
  std::string why;
  for (const Joints& leg : approach_legs(ss.cfg, ss.home, ss.pose, false)) {
    if (why.empty()) why = ss.rig.move_to(leg);
  }
  if (why.empty()) why = excite_joints(ss, f);
  if (why.empty() && f.nao) why = hold_against_weight(ss, f);
  if (why.empty() && f.nao) compensate_servos(ss, f);
  if (why.empty()) why = ss.rig.move_to(ss.pose);
  if (why.empty()) why = sweep_lead(ss, f);
  // Back the way it came, whatever happened, a signal too (unless the backend cannot move the
  // arm): from where the reference is, clear of the paper, to where it started.
  if (why.find("faulted") == std::string::npos) {
    if (!why.empty())
      std::printf("sketch-calibrate identify: %s: taking the arm back\n", why.c_str());
    for (const Joints& leg : approach_legs(ss.cfg, ss.home, ss.pose, true)) {
      if (std::string w = ss.rig.move_to(leg, false); !w.empty()) return why.empty() ? w : why;
    }
    std::printf("sketch-calibrate identify: the arm is back where it started\n");
  }
  return why;
}

}  // namespace

namespace identify {

Result<std::string> write_findings(const std::string& text, const config::RobotConfig& cfg,
                                   const Findings& f) {
  std::string out = text;
  if (f.nao) {
    auto t = set_yaml_scalar(out, "backend", "command_latency_s", fmt("%.4f", f.lead_s),
                             "MEASURED: sketch-calibrate identify (the lead with the least "
                             "tracking error)");
    if (!t) return t;
    out = *t;
    std::vector<double> gains = f.gains_before, friction = f.friction_before;
    const kinematics::JointLayout layout = cfg.layout();
    bool any = false;
    for (std::size_t k = 0; k < f.joints.size() && k < f.gain_fits.size(); ++k) {
      if (!f.gain_fits[k].ok) continue;
      for (std::size_t c = 0; c < layout.chain.size() && c < gains.size(); ++c) {
        if (layout.chain[c] != f.joints[k]) continue;
        gains[c] = f.gain_fits[k].gain_nm_rad;
        friction[c] = f.gain_fits[k].coulomb_nm;
      }
      any = true;
    }
    if (any && !gains.empty()) {
      std::string list = "[";
      for (std::size_t c = 0; c < gains.size(); ++c)
        list += (c ? ", " : "") + fmt("%.4g", gains[c]);
      list += "]";
      t = set_yaml_scalar(out, "backend", "servo_gain_nm_rad", list,
                          "MEASURED where the weight was enough: sketch-calibrate identify");
      if (!t) return t;
      out = *t;
      list = "[";
      for (std::size_t c = 0; c < friction.size(); ++c)
        list += (c ? ", " : "") + fmt("%.3g", friction[c]);
      list += "]";
      const char* note = "MEASURED with the gains: sketch-calibrate identify";
      t = set_yaml_scalar(out, "backend", "friction_nm", list, note);
      if (!t)
        t = add_yaml_key_after(out, "backend", "servo_gain_nm_rad", "friction_nm", list, note);
      if (!t) return t;
      out = *t;
    }
    return out;
  }
  for (std::size_t k = 0; k < f.joints.size() && f.effort && k < f.effort_fits.size(); ++k) {
    const identify::EffortFit& e = f.effort_fits[k];
    const config::JointConfig& j = cfg.joints[static_cast<std::size_t>(f.joints[k])];
    std::string v = "{inertia_kg_m2: " + fmt("%.4g", e.inertia_kg_m2) +
                    ", viscous_nm_s_rad: " + fmt("%.4g", e.viscous_nm_s_rad) +
                    ", coulomb_nm: " + fmt("%.4g", e.coulomb_nm);
    if (j.model.gravity_nm != 0) {
      v += ", gravity_nm: " + fmt("%.4g", e.gravity_nm) +
           ", gravity_zero_rad: " + fmt("%.4f", e.gravity_zero_rad);
    }
    v += "}";
    auto t = set_yaml_item_key(out, "joints", j.name, "model", v,
                               "MEASURED: sketch-calibrate identify, residual " +
                                   fmt("%.3g", e.residual_rms_nm) + " N·m (R² " +
                                   fmt("%.3f", e.r2) + ")");
    if (!t) return t;
    out = *t;
  }
  const config::FeedforwardConfig& ff = cfg.feedforward;
  const bool gains = ff.inertia != 0 || ff.friction != 0 || ff.gravity != 0;
  std::string block = "feedforward: {lead_s: " + fmt("%.4f", f.lead_s);
  if (f.effort) {
    block += ", inertia: " + fmt("%g", gains ? ff.inertia : 1.0) +
             ", friction: " + fmt("%g", gains ? ff.friction : 1.0) +
             ", gravity: " + fmt("%g", gains ? ff.gravity : 1.0);
  }
  if (ff.coulomb_blend_rad_s != config::FeedforwardConfig{}.coulomb_blend_rad_s)
    block += ", coulomb_blend_rad_s: " + fmt("%g", ff.coulomb_blend_rad_s);
  block += "}   # the lead MEASURED by sketch-calibrate identify\n";
  return replace_yaml_block(out, "feedforward", block);
}

}  // namespace identify

namespace {

// --write: the findings into the set-up, checked by parsing it again, written atomically.
int write_out(const Options& o, const config::RobotConfig& cfg, const Findings& f) {
  const auto edited = identify::write_findings(read_file(o.config_path), cfg, f);
  if (!edited) {
    std::fprintf(stderr, "sketch-calibrate identify: %s: %s; not changed\n", o.config_path.c_str(),
                 edited.error().c_str());
    return 1;
  }
  if (const std::string why = write_setup_checked(o.config_path, *edited); !why.empty()) {
    std::fprintf(stderr, "sketch-calibrate identify: %s not changed: %s", o.config_path.c_str(),
                 why.c_str());
    return 1;
  }
  std::printf("sketch-calibrate identify: %s: written\n", o.config_path.c_str());
  return 0;
}

}  // namespace

int run_identify(std::span<const std::string_view> args) {
  Options o;
  if (int rc = parse_identify(args, o); rc >= 0) return rc;
  auto setup = load_setup_or_report(o.config_path);
  if (!setup) return 1;
  const config::RobotConfig& cfg = setup->robot;
  auto g = motion::path_geometry(cfg);
  if (!g) {
    std::fprintf(stderr, "%s: %s\n", o.config_path.c_str(), g.error().c_str());
    return 1;
  }
  // A NAO's own lead and weight compensation are what is measured: off while it is.
  Findings f;
  f.lead_before = cfg.feedforward.lead_s;
  double pen_kg = 0;
  std::array<double, 3> tool_m{};
  if (auto* nao = std::get_if<hal::nao::NaoSettings>(&setup->backend)) {
    hal::nao::NaoArmOptions& arm =
        nao->interface == hal::nao::Interface::lola ? nao->lola.arm : nao->dcm.arm;
    f.nao = true;
    f.lead_before = arm.command_latency_s;
    if (arm.gravity_feedforward) {
      f.gains_before.assign(arm.servo_gain_nm_rad.begin(), arm.servo_gain_nm_rad.end());
      f.friction_before.assign(arm.friction_nm.begin(), arm.friction_nm.end());
    }
    pen_kg = arm.pen_mass_kg;
    tool_m = arm.tool_m;
    arm.command_latency_s = 0;
    arm.gravity_feedforward = false;
  }
  BringUp up(o.real);
  if (int rc = up.make_backend(*setup, "sketch-calibrate identify")) return rc;
  if (o.real) {  // the loop's own priority and memory lock: the excitation keeps its cycle
    const auto rtr = rt::apply_realtime(cfg.loop);
    if (!rtr) {
      std::fprintf(stderr, "sketch-calibrate identify: %s\n", rtr.error().c_str());
      return 1;
    }
    for (const std::string& w : rtr->warnings)
      std::fprintf(stderr, "sketch-calibrate identify: %s\n", w.c_str());
  }
  BringUp::install_signals(on_identify_signal);
  hal::Backend& backend = up.backend();
  f.effort = backend.command_interface() == hal::CommandInterface::effort;
  f.actuator_law = !std::holds_alternative<hal::backends::Cia402ArmOptions>(setup->backend);
  for (const config::JointConfig& j : cfg.joints) {
    if (f.effort && !(j.impedance_kp > 0)) {
      std::fprintf(stderr,
                   "sketch-calibrate identify: %s: %s has no impedance (joints[].impedance.kp "
                   "is 0): identify holds effort joints by that law, so set one\n",
                   o.config_path.c_str(), j.name.c_str());
      return 1;
    }
  }
  std::printf("sketch-calibrate identify: %s; %s\n", std::string(backend.name()).c_str(),
              f.effort ? "effort joints, held by their impedance law" : "position servos");
  if (up.power_up("sketch-calibrate identify")) return 1;
  Rig rig(cfg, *g, up, o.min_height_m);
  Session ss{o, cfg, rig, {}, {}, {}, {}, 0, {}};
  ss.pen_kg = pen_kg;
  ss.tool_m = tool_m;
  const std::string failure = identify_arm(ss, f);
  up.power_down("sketch-calibrate identify");
  if (!failure.empty()) {
    std::fprintf(stderr, "sketch-calibrate identify: %s; nothing written\n", failure.c_str());
    return Rig::stop_requested() ? 3 : 1;
  }
  report(ss, f);
  return o.write ? write_out(o, cfg, f) : 0;
}

}  // namespace sketchbot::tools
