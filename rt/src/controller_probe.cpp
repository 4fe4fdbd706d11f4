// The touch-off (controller.hpp): descend until the pen meets the paper, retract, travel on.
#include <algorithm>
#include <cmath>

#include "controller_detail.hpp"

namespace sketchbot::rt {

void Controller::begin_probe_move(ProbeStage stage, const Vector3d& to, double speed,
                                  double t) noexcept {
  probe_stage_ = stage;
  probe_from_ = ref_table_;
  probe_to_ = to;
  probe_t0_ = t;
  // A cosine profile peaks at π/2 times the mean speed.
  probe_T_ = std::max(0.3, std::numbers::pi / 2 * (to - ref_table_).norm() / speed);
}

double Controller::probe_mean_lag(double t0, double t1) const noexcept {
  double sum = 0;
  int n = 0;
  for (std::size_t k = 0; k < std::min(ph_n_, kProbeHistory); ++k) {
    if (ph_t_[k] >= t0 && ph_t_[k] <= t1) {
      sum += ph_lag_[k];
      ++n;
    }
  }
  return n > 0 ? sum / n : 0.0;
}

bool Controller::probe_line(double t0, double t1, double& a, double& b) const noexcept {
  double n = 0, st = 0, sz = 0, stt = 0, stz = 0;
  for (std::size_t k = 0; k < std::min(ph_n_, kProbeHistory); ++k) {
    if (ph_t_[k] < t0 || ph_t_[k] > t1) continue;
    n += 1;
    st += ph_t_[k];
    sz += ph_z_[k];
    stt += ph_t_[k] * ph_t_[k];
    stz += ph_t_[k] * ph_z_[k];
  }
  const double den = n * stt - st * st;
  if (n < 3 || std::abs(den) < 1e-12) return false;
  b = (n * stz - st * sz) / den;
  a = (sz - b * st) / n;
  return true;
}

void Controller::probe_cycle(double t, const Joints& measured, Joints& q, Joints& qd) noexcept {
  const double top_z = g_.drawing_height_m + g_.lift_m;
  const std::size_t i = probe_i_;
  const Vector3d top(probe_.xy_m[i][0], probe_.xy_m[i][1], top_z);
  Vector3d p = ref_table_;
  qd = {};
  switch (probe_stage_) {
    case ProbeStage::descend: {
      const double tau = t - probe_t0_;
      p = top - Vector3d(0, 0, probe_.speed_m_s * tau);
      // The measurement answers the last cycle's reference: how far the tip stays above it.
      const double z_meas = table_of(measured).z();
      const std::size_t slot = ph_n_++ % kProbeHistory;
      ph_t_[slot] = tau;
      ph_lag_[slot] = z_meas - ref_table_.z();
      ph_z_[slot] = z_meas;
      constexpr double kFreeFrom = kProbeFreeAirS, kFreeTo = 0.8, kNow = 0.1, kPress = 0.3;
      ProbeResult& r = probe_results_[i];
      const double base = probe_mean_lag(tau - kFreeFrom, tau - kFreeTo);
      if (tau >= kFreeFrom) {
        probe_hits_ =
            probe_mean_lag(tau - kNow, tau) - base > probe_.threshold_m ? probe_hits_ + 1 : 0;
        if (probe_hits_ >= 3) {
          // Where the free-air line meets the pressing one; the last measurement if they are
          // parallel (no slope change seen).
          double a1 = 0, b1 = 0, a2 = 0, b2 = 0, z = z_meas;
          if (probe_line(tau - kFreeFrom, tau - kFreeTo, a1, b1) &&
              probe_line(tau - kPress, tau, a2, b2) && std::abs(b1 - b2) > 1e-6) {
            const double tc = (a2 - a1) / (b1 - b2);
            if (tc > tau - kFreeFrom && tc < tau) z = a1 + b1 * tc;
          }
          r = {top.x(), top.y(), true, z, base};
          probe_done_ = i + 1;
          begin_probe_move(ProbeStage::retract, top, probe_.travel_m_s / 2, t);
          p = ref_table_;  // hold this cycle
          break;
        }
      }
      if (p.z() < g_.drawing_height_m - probe_.below_m) {
        r = {top.x(), top.y(), false, p.z(), base};
        probe_done_ = i + 1;
        probe_missed_ = true;
        begin_probe_move(ProbeStage::retract, top, probe_.travel_m_s / 2, t);
        p = ref_table_;
      }
      break;
    }
    case ProbeStage::retract:
    case ProbeStage::travel: {
      const double x = std::clamp((t - probe_t0_) / probe_T_, 0.0, 1.0);
      p = probe_from_ + (probe_to_ - probe_from_) * cosine_step(x);
      if (x < 1.0) break;
      if (probe_stage_ == ProbeStage::travel) {  // above the next point: down
        probe_stage_ = ProbeStage::descend;
        probe_t0_ = t;
        probe_hits_ = 0;
        ph_n_ = 0;
      } else if (probe_missed_) {
        begin_stop(StopReason::no_contact, -1, t);
      } else if (i + 1 < probe_.count) {
        probe_i_ = i + 1;
        begin_probe_move(ProbeStage::travel,
                         Vector3d(probe_.xy_m[i + 1][0], probe_.xy_m[i + 1][1], top_z),
                         probe_.travel_m_s, t);
      } else {  // every point done: back as after a drawing
        phase_ = Phase::ret;
        t_draw_end_ = t;
        t_return_end_ = t + (m_.has_rest ? rest_time(q_end_) : move_time(q_end_, q_home_));
      }
      break;
    }
  }
  if (!reach(p, q)) {
    begin_stop(StopReason::ik_failure, -1, t);
    q = ref_;
  }
}

}  // namespace sketchbot::rt
