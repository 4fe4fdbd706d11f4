#include "identify/identify_fit.hpp"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <stdexcept>

#include <Eigen/Dense>

namespace sketchbot::tools::identify {

namespace {

// One pass of the second-order Butterworth low-pass (bilinear transform), started at rest on
// the first sample.
std::vector<double> butterworth_pass(const std::vector<double>& x, double k) {
  const double norm = 1.0 / (1.0 + std::numbers::sqrt2 * k + k * k);
  const double b0 = k * k * norm, b1 = 2 * b0, b2 = b0;
  const double a1 = 2 * (k * k - 1) * norm, a2 = (1 - std::numbers::sqrt2 * k + k * k) * norm;
  std::vector<double> y(x.size());
  double x1 = x.front(), x2 = x.front(), y1 = x.front(), y2 = x.front();
  for (std::size_t n = 0; n < x.size(); ++n) {
    y[n] = b0 * x[n] + b1 * x1 + b2 * x2 - a1 * y1 - a2 * y2;
    x2 = x1;
    x1 = x[n];
    y2 = y1;
    y1 = y[n];
  }
  return y;
}

// Least squares with the first `nonneg` coefficients held ≥ 0: a column whose coefficient
// comes out negative is dropped (its coefficient 0) and the rest fitted again.
Eigen::VectorXd nonneg_lsq(const Eigen::MatrixXd& a, const Eigen::VectorXd& b, int nonneg,
                           std::string& note, const char* const* names) {
  std::vector<bool> used(static_cast<std::size_t>(a.cols()), true);
  for (;;) {
    std::vector<int> cols;
    for (int c = 0; c < a.cols(); ++c) {
      if (used[static_cast<std::size_t>(c)]) cols.push_back(c);
    }
    Eigen::MatrixXd sub(a.rows(), static_cast<Eigen::Index>(cols.size()));
    for (std::size_t j = 0; j < cols.size(); ++j)
      sub.col(static_cast<Eigen::Index>(j)) = a.col(cols[j]);
    const Eigen::VectorXd x = sub.colPivHouseholderQr().solve(b);
    Eigen::VectorXd full = Eigen::VectorXd::Zero(a.cols());
    int worst = -1;
    for (std::size_t j = 0; j < cols.size(); ++j) {
      full[cols[j]] = x[static_cast<Eigen::Index>(j)];
      if (cols[j] < nonneg && x[static_cast<Eigen::Index>(j)] < 0 &&
          (worst < 0 || x[static_cast<Eigen::Index>(j)] < full[worst]))
        worst = cols[j];
    }
    if (worst < 0) return full;
    used[static_cast<std::size_t>(worst)] = false;
    note += std::string(note.empty() ? "" : "; ") + names[worst] + " came out negative: held at 0";
  }
}

double rms_about_mean(const Eigen::VectorXd& v) {
  return std::sqrt((v.array() - v.mean()).square().mean());
}

}  // namespace

std::vector<double> zero_phase_lowpass(const std::vector<double>& x, double period_s,
                                       double cutoff_hz) {
  if (x.size() < 2) return x;
  const double k = std::tan(std::numbers::pi * std::min(cutoff_hz * period_s, 0.45));
  // Padded by odd reflection, so the ends start and finish on the signal's own slope.
  const std::size_t pad = std::min<std::size_t>(x.size() - 1, 60);
  std::vector<double> p;
  p.reserve(x.size() + 2 * pad);
  for (std::size_t i = pad; i > 0; --i) p.push_back(2 * x.front() - x[i]);
  p.insert(p.end(), x.begin(), x.end());
  for (std::size_t i = 1; i <= pad; ++i) p.push_back(2 * x.back() - x[x.size() - 1 - i]);
  std::vector<double> f = butterworth_pass(p, k);
  std::reverse(f.begin(), f.end());
  f = butterworth_pass(f, k);
  std::reverse(f.begin(), f.end());
  return {f.begin() + static_cast<std::ptrdiff_t>(pad),
          f.begin() + static_cast<std::ptrdiff_t>(pad + x.size())};
}

namespace {

// The torque at sample k + shift, linearly between samples.
double at_shift(const std::vector<double>& x, double k) {
  const double c = std::clamp(k, 0.0, static_cast<double>(x.size() - 1));
  const auto i = static_cast<std::size_t>(std::floor(c));
  const double w = c - static_cast<double>(i);
  return i + 1 < x.size() ? x[i] * (1 - w) + x[i + 1] * w : x[i];
}

EffortFit fit_effort_at(const std::vector<double>& qf, const std::vector<double>& tf,
                        double period_s, const EffortFitOptions& o, double shift) {
  const auto n = static_cast<int>(qf.size());
  const int first = std::max(o.trim, 3), last = n - std::max(o.trim, 3);
  const int rows = last - first;
  Eigen::MatrixXd a(rows, 4);
  Eigen::VectorXd b(rows);
  const double t2 = period_s * period_s;
  for (int r = 0; r < rows; ++r) {
    const auto k = static_cast<std::size_t>(first + r);
    const double v = (qf[k + 1] - qf[k - 1]) / (2 * period_s);
    const double acc = (qf[k + 1] - 2 * qf[k] + qf[k - 1]) / t2;
    a(r, 0) = acc;
    a(r, 1) = v;
    a(r, 2) = std::clamp(v / std::max(o.blend_rad_s, 1e-9), -1.0, 1.0);
    a(r, 3) = o.gravity ? std::sin(qf[k] - o.gravity_zero_rad) : 1.0;
    b[r] = at_shift(tf, static_cast<double>(k) + shift) +
           0.5 * period_s * (o.law_kp * v + o.law_kd * acc);
  }
  static const char* const kNames[] = {"the inertia", "the viscous friction",
                                       "the Coulomb friction", "the weight"};
  EffortFit f;
  const Eigen::VectorXd x = nonneg_lsq(a, b, 3, f.note, kNames);
  f.inertia_kg_m2 = x[0];
  f.viscous_nm_s_rad = x[1];
  f.coulomb_nm = x[2];
  if (o.gravity) {
    // g·sin(q − q_g) with g < 0 is the same weight turned over: keep g ≥ 0.
    f.gravity_nm = std::abs(x[3]);
    f.gravity_zero_rad = x[3] >= 0 ? o.gravity_zero_rad : o.gravity_zero_rad + std::numbers::pi;
    f.gravity_zero_rad = std::remainder(f.gravity_zero_rad, 2 * std::numbers::pi);
  } else {
    f.bias_nm = x[3];
  }
  const Eigen::VectorXd res = b - a * x;
  f.residual_rms_nm = std::sqrt(res.squaredNorm() / rows);
  f.torque_rms_nm = rms_about_mean(b);
  f.r2 = f.torque_rms_nm > 0 ? 1 - std::pow(f.residual_rms_nm / f.torque_rms_nm, 2) : 0;
  f.torque_age_cycles = shift;
  f.samples = rows;
  return f;
}

}  // namespace

EffortFit fit_effort(const std::vector<double>& q, const std::vector<double>& tau, double period_s,
                     const EffortFitOptions& o) {
  const auto n = static_cast<int>(std::min(q.size(), tau.size()));
  if (n < 4 * o.trim || n < 20) throw std::invalid_argument("too few samples for the fit");
  const std::vector<double> qf =
      zero_phase_lowpass({q.begin(), q.begin() + n}, period_s, o.cutoff_hz);
  const std::vector<double> tf =
      zero_phase_lowpass({tau.begin(), tau.begin() + n}, period_s, o.cutoff_hz);
  double moving = 0;
  for (int k = 1; k + 1 < n; ++k) {
    const auto u = static_cast<std::size_t>(k);
    moving = std::max(moving, std::abs(qf[u + 1] - qf[u - 1]) / (2 * period_s));
  }
  if (!(moving > 10 * o.blend_rad_s)) throw std::invalid_argument("the record does not move");
  EffortFit best;
  best.residual_rms_nm = INFINITY;
  for (double s = -o.max_age_cycles; s <= o.max_age_cycles + 1e-9; s += 0.25) {
    EffortFit f = fit_effort_at(qf, tf, period_s, o, s);
    if (f.residual_rms_nm < best.residual_rms_nm) best = f;
  }
  return best;
}

ServoFit fit_servo(const std::vector<double>& u, const std::vector<double>& q, double period_s,
                   int max_delay) {
  const auto n = static_cast<int>(std::min(u.size(), q.size()));
  const int first = std::max(max_delay + 2, 2);
  if (n - first < 40) throw std::invalid_argument("too few samples for the fit");
  const int rows = n - first;
  Eigen::VectorXd y(rows);
  for (int r = 0; r < rows; ++r) y[r] = q[static_cast<std::size_t>(first + r)];
  const double motion = rms_about_mean(y);
  if (!(motion > 1e-4)) throw std::invalid_argument("the record does not move");
  ServoFit best;
  double best_res = INFINITY;
  for (int d = 0; d <= max_delay; ++d) {
    Eigen::MatrixXd a(rows, 5);
    for (int r = 0; r < rows; ++r) {
      const auto k = static_cast<std::size_t>(first + r);
      a(r, 0) = q[k - 1];
      a(r, 1) = q[k - 2];
      a(r, 2) = u[k - static_cast<std::size_t>(d)];
      a(r, 3) = u[k - static_cast<std::size_t>(d) - 1];
      a(r, 4) = 1.0;
    }
    const Eigen::VectorXd x = a.colPivHouseholderQr().solve(y);
    const double res = std::sqrt((y - a * x).squaredNorm() / rows);
    if (res < best_res) {
      best_res = res;
      best = ServoFit{};
      best.delay_cycles = d;
      best.a1 = x[0];
      best.a2 = x[1];
      best.b0 = x[2];
      best.b1 = x[3];
      best.offset = x[4];
    }
  }
  ServoFit& f = best;
  f.residual_rms_rad = best_res;
  f.motion_rms_rad = motion;
  f.samples = rows;
  // The poles: z² − a1·z − a2 = 0.
  const std::complex<double> disc = std::sqrt(std::complex<double>(f.a1 * f.a1 + 4 * f.a2, 0));
  const double p = std::max(std::abs((f.a1 + disc) / 2.0), std::abs((f.a1 - disc) / 2.0));
  f.time_constant_s = p > 0 && p < 1 ? -period_s / std::log(p) : INFINITY;
  const double den = 1 - f.a1 - f.a2;
  f.dc_gain = den != 0 ? (f.b0 + f.b1) / den : 0;
  // Group delay at DC of z^-d·B(z⁻¹)/A(z⁻¹): d + Σj·b_j/Σb_j − Σi·α_i/Σα_i.
  const double sb = f.b0 + f.b1;
  const double gb = sb != 0 ? f.b1 / sb : 0;
  const double ga = den != 0 ? (-f.a1 - 2 * f.a2) / den : 0;
  f.ramp_lag_s = (f.delay_cycles + gb - ga) * period_s;
  return f;
}

GainFit fit_servo_gain(double offset_above_rad, double offset_below_rad, double gravity_nm,
                       double min_torque_nm) {
  GainFit g;
  g.offset_rad = 0.5 * (offset_above_rad + offset_below_rad);
  const double half_band = 0.5 * std::abs(offset_above_rad - offset_below_rad);
  if (std::abs(gravity_nm) < min_torque_nm) {
    g.why = "the weight's torque here is too small to say";
    return g;
  }
  if (g.offset_rad * gravity_nm <= 0 || std::abs(g.offset_rad) < 1e-4) {
    g.why = "the joint does not give way to its weight";
    return g;
  }
  g.ok = true;
  g.gain_nm_rad = gravity_nm / g.offset_rad;
  g.coulomb_nm = g.gain_nm_rad * half_band;
  return g;
}

double best_lead(const std::vector<double>& leads, const std::vector<double>& rms) {
  if (leads.empty() || leads.size() != rms.size()) return 0;
  const auto i = static_cast<std::size_t>(std::min_element(rms.begin(), rms.end()) - rms.begin());
  if (i == 0 || i + 1 == leads.size()) return leads[i];
  const double x0 = leads[i - 1], x1 = leads[i], x2 = leads[i + 1];
  const double y0 = rms[i - 1], y1 = rms[i], y2 = rms[i + 1];
  const double d1 = (y1 - y0) / (x1 - x0), d2 = (y2 - y1) / (x2 - x1);
  const double curv = (d2 - d1) / (x2 - x0);
  if (!(curv > 0)) return x1;
  const double v = 0.5 * (x0 + x1) - d1 / (2 * curv);
  return std::clamp(v, x0, x2);
}

SpeedLimit fastest_within(const std::vector<double>& speed, const std::vector<double>& accel,
                          const std::vector<double>& rms, double max_rms) {
  SpeedLimit l;
  const std::size_t n = std::min({speed.size(), accel.size(), rms.size()});
  if (n == 0 || rms[0] > max_rms) return l;
  std::size_t i = 0;
  while (i + 1 < n && rms[i + 1] <= max_rms) ++i;
  if (i + 1 == n) {
    l.speed = speed[i];
    l.accel = accel[i];
    l.bounded = false;
    return l;
  }
  const double w = (max_rms - rms[i]) / (rms[i + 1] - rms[i]);
  l.speed = speed[i] + w * (speed[i + 1] - speed[i]);
  l.accel = accel[i] + w * (accel[i + 1] - accel[i]);
  return l;
}

}  // namespace sketchbot::tools::identify
