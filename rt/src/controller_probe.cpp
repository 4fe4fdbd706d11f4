// The touch-off (controller.hpp): descend until the pen meets the paper, retract, travel on.
// Its cycle runs once per cycle of the probe phase: no allocation, no locks, no printing.
#include <algorithm>
#include <cmath>

#include "controller_detail.hpp"

namespace sketchbot::rt {

void Controller::Probe::move(Controller& c, Stage s, const Vector3d& p, double speed,
                             double t) noexcept {
  stage = s;
  from = c.ref_table_;
  to = p;
  t0 = t;
  // A cosine profile peaks at π/2 times the mean speed.
  T = std::max(0.3, std::numbers::pi / 2 * (p - c.ref_table_).norm() / speed);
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

void Controller::Probe::reference(Controller& c, const CycleInput& in, const Joints& measured,
                                  Reference& r) noexcept {
  const double t = in.t_s;
  Joints& q = r.q;
  const double top_z = c.g_.drawing_height_m + c.g_.lift_m;
  const ProbeOptions& o = c.probe_;
  const Vector3d top(o.xy_m[i][0], o.xy_m[i][1], top_z);
  Vector3d p = c.ref_table_;
  switch (stage) {
    case Stage::descend: {
      const double tau = t - t0;
      p = top - Vector3d(0, 0, o.speed_m_s * tau);
      // The measurement answers the last cycle's reference: how far the tip stays above it.
      const double z_meas = c.table_of(measured).z();
      const std::size_t slot = c.ph_n_++ % kProbeHistory;
      c.ph_t_[slot] = tau;
      c.ph_lag_[slot] = z_meas - c.ref_table_.z();
      c.ph_z_[slot] = z_meas;
      constexpr double kFreeFrom = kProbeFreeAirS, kFreeTo = 0.8, kNow = 0.1, kPress = 0.3;
      ProbeResult& found = c.probe_results_[i];
      const double base = c.probe_mean_lag(tau - kFreeFrom, tau - kFreeTo);
      if (tau >= kFreeFrom) {
        hits = c.probe_mean_lag(tau - kNow, tau) - base > o.threshold_m ? hits + 1 : 0;
        if (hits >= 3) {
          // Where the free-air line meets the pressing one; the last measurement if they are
          // parallel (no slope change seen).
          double a1 = 0, b1 = 0, a2 = 0, b2 = 0, z = z_meas;
          if (c.probe_line(tau - kFreeFrom, tau - kFreeTo, a1, b1) &&
              c.probe_line(tau - kPress, tau, a2, b2) && std::abs(b1 - b2) > 1e-6) {
            const double tc = (a2 - a1) / (b1 - b2);
            if (tc > tau - kFreeFrom && tc < tau) z = a1 + b1 * tc;
          }
          found = {top.x(), top.y(), true, z, base};
          c.probe_done_ = i + 1;
          move(c, Stage::retract, top, o.travel_m_s / 2, t);
          p = c.ref_table_;  // hold this cycle
          break;
        }
      }
      if (p.z() < c.g_.drawing_height_m - o.below_m) {
        found = {top.x(), top.y(), false, p.z(), base};
        c.probe_done_ = i + 1;
        missed = true;
        move(c, Stage::retract, top, o.travel_m_s / 2, t);
        p = c.ref_table_;
      }
      break;
    }
    case Stage::retract:
    case Stage::travel: {
      const double x = std::clamp((t - t0) / T, 0.0, 1.0);
      p = from + (to - from) * cosine_step(x);
      if (x < 1.0) break;
      if (stage == Stage::travel) {  // above the next point: down
        stage = Stage::descend;
        t0 = t;
        hits = 0;
        c.ph_n_ = 0;
      } else if (missed) {
        c.begin_stop(StopReason::no_contact, -1, t);
      } else if (i + 1 < o.count) {
        ++i;
        move(c, Stage::travel, Vector3d(o.xy_m[i][0], o.xy_m[i][1], top_z), o.travel_m_s, t);
      } else {  // every point done: back as after a drawing
        c.next(Return{});
        c.t_draw_end_ = t;
        c.t_return_end_ =
            t + (c.m_.has_rest ? c.rest_time(c.q_end_) : c.move_time(c.q_end_, c.q_home_));
      }
      break;
    }
  }
  if (!c.reach(p, q)) {
    c.begin_stop(StopReason::ik_failure, -1, t);
    q = c.ref_;
  }
  // The rates by a difference while the touch-off goes on.
  if (in.dt_s > 0 && !c.has_next_) {
    for (std::size_t k = 0; k < c.n_; ++k) r.qd[k] = (q[k] - c.ref_[k]) / in.dt_s;
  }
}

}  // namespace sketchbot::rt
