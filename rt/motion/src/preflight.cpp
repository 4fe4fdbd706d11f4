#include "sketchbot/motion/preflight.hpp"

#include <cmath>
#include <cstdio>

#include "sketchbot/kinematics/fk.hpp"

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

Result<> check_rest_moves(const Plan& plan, const TimedPath& path, const PathGeometry& g,
                          const std::vector<kinematics::DrivenJoints>& via,
                          const kinematics::DrivenJoints& rest, double table_edge_y_m) {
  const Eigen::Matrix3d a_inv = g.table_to_robot.a.inverse();
  const double floor_m = g.drawing_height_m + g.lift_m / 2;
  // The lowest the tip goes over the table on the way from q0 to the rest pose, by the
  // waypoints (each leg straight in joint space, as the controller moves).
  auto lowest = [&](const kinematics::DrivenJoints& q0) {
    double low = INFINITY;
    kinematics::DrivenJoints from = q0;
    for (std::size_t leg = 0; leg <= via.size(); ++leg) {
      kinematics::DrivenJoints to = leg < via.size() ? from : rest;
      if (leg < via.size()) {
        for (int i = 0; i < 3; ++i) {
          if (!std::isnan(via[leg][i])) to[i] = via[leg][i];
        }
      }
      constexpr int kSteps = 64;
      for (int k = 0; k <= kSteps; ++k) {
        const double s = static_cast<double>(k) / kSteps;
        const kinematics::DrivenJoints q = from + (to - from) * s;
        const Eigen::Vector3d p = a_inv * (kinematics::fk(g.arm, q) - g.table_to_robot.t);
        if (p.y() >= table_edge_y_m) low = std::min(low, p.z());
      }
      from = to;
    }
    return low;
  };
  auto refuse = [&](const std::string& where, double low) {
    char b[512];
    std::snprintf(b, sizeof b,
                  "the move to the rest pose (safety.rest_pose) from %s would bring the pen "
                  "tip to %.1f mm above the paper over the table (at least %.1f mm is needed): "
                  "choose a rest pose the arm reaches from above the paper",
                  where.c_str(), (low - g.drawing_height_m) * 1e3, g.lift_m / 2 * 1e3);
    return fail(b);
  };
  kinematics::DrivenJoints seed = kinematics::DrivenJoints::Zero();
  kinematics::DrivenJoints q;
  if (table_ik(g, path.end_m(), seed, q) == kinematics::IkStatus::ok) {
    seed = q;
    if (const double low = lowest(q); low < floor_m) return refuse("the path's end", low);
  }
  for (std::size_t i = 0; i < plan.strokes.size(); ++i) {
    const Stroke& st = plan.strokes[i];
    for (std::size_t j = 0; j < st.points_m.size(); ++j) {
      const Eigen::Vector3d p(st.points_m[j][0], st.points_m[j][1], g.drawing_height_m + g.lift_m);
      if (table_ik(g, p, seed, q) != kinematics::IkStatus::ok) continue;  // preflight's to say
      seed = q;
      if (const double low = lowest(q); low < floor_m) {
        return refuse(plan.source_file + ":" + std::to_string(st.mark.line) + ":" +
                          std::to_string(st.mark.column) + " (stroke " + std::to_string(i + 1) +
                          ", point " + std::to_string(j + 1) + ", lifted)",
                      low);
      }
    }
  }
  return ok();
}

}  // namespace sketchbot::motion
