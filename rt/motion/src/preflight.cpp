#include "sketchbot/motion/preflight.hpp"

#include <cmath>
#include <cstdio>

namespace sketchbot::motion {

using Eigen::Vector3d;
using kinematics::DrivenJoints;
using kinematics::IkStatus;

namespace {

std::string where_point(const Plan& plan, int stroke, int point, const Vector3d& p) {
  char buf[200];
  const Stroke& s = plan.strokes[static_cast<std::size_t>(stroke)];
  std::snprintf(buf, sizeof buf, "%s:%d:%d: stroke %d, point %d (x %.4f, y %.4f, z %.4f m)",
                plan.source_file.c_str(), s.mark.line, s.mark.column, stroke, point, p.x(), p.y(),
                p.z());
  return buf;
}

std::string where_sample(const Plan& plan, const Segment& seg, double t, const Vector3d& p) {
  char buf[240];
  const Stroke& s = plan.strokes[static_cast<std::size_t>(seg.stroke)];
  switch (seg.kind) {
    case SegmentKind::draw:
      if (seg.arc) {
        std::snprintf(buf, sizeof buf, "%s:%d:%d: stroke %d, rounding the corner at point %d",
                      plan.source_file.c_str(), s.mark.line, s.mark.column, seg.stroke, seg.point);
      } else {
        std::snprintf(buf, sizeof buf, "%s:%d:%d: stroke %d, between points %d and %d",
                      plan.source_file.c_str(), s.mark.line, s.mark.column, seg.stroke, seg.point,
                      seg.point + 1);
      }
      break;
    case SegmentKind::lift:
      std::snprintf(buf, sizeof buf, "%s:%d:%d: lifting the pen after stroke %d",
                    plan.source_file.c_str(), s.mark.line, s.mark.column, seg.stroke);
      break;
    case SegmentKind::travel:
      std::snprintf(buf, sizeof buf, "%s:%d:%d: pen-up move to stroke %d", plan.source_file.c_str(),
                    s.mark.line, s.mark.column, seg.stroke);
      break;
    case SegmentKind::lower:
      std::snprintf(buf, sizeof buf, "%s:%d:%d: lowering the pen onto stroke %d",
                    plan.source_file.c_str(), s.mark.line, s.mark.column, seg.stroke);
      break;
  }
  char tail[120];
  std::snprintf(tail, sizeof tail, ", t = %.3f s (x %.4f, y %.4f, z %.4f m)", t, p.x(), p.y(),
                p.z());
  return std::string(buf) + tail;
}

}  // namespace

Result<PreflightReport> preflight(const Plan& plan, const TimedPath& path, const PathGeometry& g,
                                  double period_s) {
  PreflightReport r;
  // Every vertex, on the paper and lifted.
  DrivenJoints seed = DrivenJoints::Zero();
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const Stroke& s = plan.strokes[i];
    for (std::size_t k = 0; k < s.points_m.size(); ++k) {
      for (double z : {g.drawing_height_m, g.drawing_height_m + g.lift_m}) {
        const bool lifted_matters = k == 0 || k + 1 == s.points_m.size();
        if (z != g.drawing_height_m && !lifted_matters) continue;
        const Vector3d p(s.points_m[k][0], s.points_m[k][1], z);
        DrivenJoints q;
        const IkStatus st = table_ik(g, p, seed, q);
        ++r.samples;
        if (st != IkStatus::ok) {
          return fail(where_point(plan, static_cast<int>(i), static_cast<int>(k), p) + ": " +
                      std::string(kinematics::message(st)) +
                      (z != g.drawing_height_m ? " (with the pen lifted)" : ""));
        }
        seed = q;
      }
    }
  }
  // Every cycle's sample, and the joint speed between consecutive ones.
  DrivenJoints prev = DrivenJoints::Zero(), prev2 = DrivenJoints::Zero();
  bool have_prev = false, have_prev2 = false;
  std::string failure;
  const auto n = static_cast<long>(std::ceil(path.duration_s() / period_s));
  for (long k = 0; k <= n; ++k) {
    const double t = std::min(path.duration_s(), static_cast<double>(k) * period_s);
    const PathSample s = path.sample(t);
    DrivenJoints q;
    const IkStatus st = table_ik(g, s.p_m, have_prev ? prev : seed, q);
    ++r.samples;
    const Segment& seg = path.segments()[static_cast<std::size_t>(s.segment)];
    if (st != IkStatus::ok) {
      return fail(where_sample(plan, seg, t, s.p_m) + ": " + std::string(kinematics::message(st)));
    }
    // A joint's rate over its limit: the peak kept, over 1 the first failure.
    auto over = [&](double ratio, double& peak, int j, const char* what) -> bool {
      peak = std::max(peak, ratio);
      if (ratio <= 1.0) return false;
      char buf[120];
      std::snprintf(buf, sizeof buf, ": joint %d would %s at %.2f× its limit", j, what, ratio);
      failure = where_sample(plan, seg, t, s.p_m) + buf;
      return true;
    };
    for (int j = 0; j < 3 && have_prev; ++j) {
      const auto jk = static_cast<std::size_t>(j);
      const double speed = std::abs(q[j] - prev[j]) / period_s;
      if (over(speed / g.max_speed_rad_s[jk], r.peak_speed_ratio, j, "move")) return fail(failure);
      if (!have_prev2 || !(g.max_accel_rad_s2[jk] > 0)) continue;
      const double accel = std::abs(q[j] - 2 * prev[j] + prev2[j]) / (period_s * period_s);
      if (over(accel / g.max_accel_rad_s2[jk], r.peak_accel_ratio, j, "accelerate")) {
        return fail(failure);
      }
    }
    prev2 = prev;
    have_prev2 = have_prev;
    prev = q;
    have_prev = true;
  }
  return r;
}

}  // namespace sketchbot::motion
