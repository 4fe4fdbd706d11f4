#include "sketchd/run_plan.hpp"

#include <cmath>
#include <cstdio>

namespace sketchbot::tools {

namespace {

// The touch-off's points as a plan of dots (the path between them), and the probe options.
// No points given: the drawing region's centre.
motion::Plan touch_off_plan(const config::RobotConfig& cfg,
                            const std::vector<std::array<double, 2>>& points,
                            rt::ProbeOptions& probe) {
  std::vector<std::array<double, 2>> at = points;
  if (at.empty()) {
    at.push_back(
        {(cfg.table.x_min_m + cfg.table.x_max_m) / 2, (cfg.table.y_min_m + cfg.table.y_max_m) / 2});
  }
  motion::Plan plan;
  plan.source_file = "touch-off";
  probe.count = at.size();
  for (std::size_t i = 0; i < at.size(); ++i) {
    probe.xy_m[i] = at[i];
    motion::Stroke dot;
    dot.points_m = {at[i]};
    plan.strokes.push_back(dot);
  }
  return plan;
}

// The touch-off's contact test needs its history and its free air: the descent starts one
// lift above the configured paper, and its first kProbeFreeAirS must be off the paper, with
// 0.5 mm to spare for a paper higher than configured.
Result<> check_touch_off(const config::RobotConfig& cfg, const rt::ProbeOptions& probe) {
  char b[256];
  const double cycles = rt::Controller::kProbeFreeAirS / cfg.loop.period_s;
  if (cycles + 1 > static_cast<double>(rt::Controller::kProbeHistory)) {
    std::snprintf(b, sizeof b,
                  "loop.period_s %.4f s is too short for the touch-off: its contact test looks "
                  "back %.1f s, %.0f cycles, and holds %zu",
                  cfg.loop.period_s, rt::Controller::kProbeFreeAirS, cycles,
                  rt::Controller::kProbeHistory);
    return fail(b);
  }
  const double free_air_m = probe.speed_m_s * rt::Controller::kProbeFreeAirS + 0.0005;
  if (cfg.table.pen_up_lift_m < free_air_m) {
    std::snprintf(b, sizeof b,
                  "table.pen_up_lift_m %.1f mm is too low for the touch-off: it descends from "
                  "one lift above the paper and needs %.1f mm of free air (%.1f s at %.1f mm/s, "
                  "and 0.5 mm)",
                  cfg.table.pen_up_lift_m * 1e3, free_air_m * 1e3, rt::Controller::kProbeFreeAirS,
                  probe.speed_m_s * 1e3);
    return fail(b);
  }
  return ok();
}

// --resume: the plan from where that run stopped, if it was this plan on this set-up.
int resume(const SketchdOptions& o, RunPlan& rp) {
  auto at = read_resume(o.resume_path);
  if (!at) {
    std::fprintf(stderr, "sketchd: --resume: %s\n", at.error().c_str());
    return 1;
  }
  if (at->plan_hash != rp.plan_hash) {
    std::fprintf(stderr, "sketchd: --resume: %s was written for another plan (hash %s; %s is %s)\n",
                 o.resume_path.c_str(), at->plan_hash.c_str(), o.plan_path.c_str(),
                 rp.plan_hash.c_str());
    return 1;
  }
  if (at->config_hash != rp.config_hash) {
    std::fprintf(stderr,
                 "sketchd: --resume: %s was written with another set-up (hash %s; %s is %s)\n",
                 o.resume_path.c_str(), at->config_hash.c_str(), o.config_path.c_str(),
                 rp.config_hash.c_str());
    return 1;
  }
  auto rest = remaining_plan(rp.plan, *at);
  if (!rest) {
    std::fprintf(stderr, "sketchd: --resume: %s: %s\n", o.resume_path.c_str(),
                 rest.error().c_str());
    return 1;
  }
  rp.stroke_base = rest->first_stroke;
  if (rp.stroke_base == at->completed_strokes) rp.resumed_point_offset = rest->point_offset;
  rp.resumed = *at;
  std::printf(
      "sketchd: resuming at stroke %d of %d (%.1f mm of it drawn before; the seam is %.3f mm "
      "off the stroke)\n",
      rp.stroke_base + 1, rp.strokes, rest->drawn_m * 1e3, rest->seam_offset_m * 1e3);
  rp.plan = std::move(rest->plan);
  return 0;
}

// The descent goes below the configured paper: every touch-off point must be reachable there.
int check_touch_off_reach(const RunPlan& rp) {
  const rt::ProbeOptions& probe = rp.probe;
  for (std::size_t i = 0; i < probe.count; ++i) {
    const Eigen::Vector3d low(probe.xy_m[i][0], probe.xy_m[i][1],
                              rp.geometry->drawing_height_m - probe.below_m);
    kinematics::DrivenJoints d, seed = kinematics::DrivenJoints::Zero();
    if (const auto st = motion::table_ik(*rp.geometry, low, seed, d);
        st != kinematics::IkStatus::ok) {
      std::fprintf(stderr,
                   "sketchd: touch-off point %zu (x %.4f, y %.4f m) cannot be reached %.1f mm "
                   "below the configured paper: %s\n",
                   i + 1, low.x(), low.y(), probe.below_m * 1e3,
                   std::string(kinematics::message(st)).c_str());
      return 1;
    }
  }
  return 0;
}

// The way to the rest pose (through its via poses) from the plan's end stays clear.
int check_rest(const config::RobotConfig& cfg, const RunPlan& rp) {
  if (cfg.safety.rest_pose_rad.empty()) return 0;
  const kinematics::JointLayout layout = cfg.layout();
  auto driven = [&](const std::vector<double>& q) {
    kinematics::DrivenJoints d;
    for (int k = 0; k < 3; ++k)
      d[k] = q[static_cast<std::size_t>(layout.driven[static_cast<std::size_t>(k)])];
    return d;
  };
  std::vector<kinematics::DrivenJoints> via;
  for (const auto& w : cfg.safety.rest_via_rad) via.push_back(driven(w));
  if (auto r = motion::check_rest_moves(rp.plan, *rp.path, *rp.geometry, via,
                                        driven(cfg.safety.rest_pose_rad),
                                        cfg.table.y_min_m - config::kTableEdgeMarginM);
      !r) {
    std::fprintf(stderr, "sketchd: preflight failed: %s\n", r.error().c_str());
    return 1;
  }
  return 0;
}

// The stops for the operator: wherever the next stroke wants another pen, and with
// --refill-every-m after the stroke in which that much line since the last refill is drawn.
int plan_stops(const SketchdOptions& o, RunPlan& rp) {
  rp.stops = {};
  const auto& strokes = rp.plan.strokes;
  double since_m = 0;
  for (std::size_t k = 0; k + 1 < strokes.size(); ++k) {
    const auto& pts = strokes[k].points_m;
    for (std::size_t i = 1; i < pts.size(); ++i)
      since_m += std::hypot(pts[i][0] - pts[i - 1][0], pts[i][1] - pts[i - 1][1]);
    const bool change = strokes[k + 1].pen != strokes[k].pen;
    const bool refill = o.refill_every_m > 0 && since_m >= o.refill_every_m;
    if (!change && !refill) continue;
    if (rp.stops.count >= rt::kMaxDrawStops) {
      std::fprintf(stderr,
                   "sketchd: more than %zu pen changes and refills in one run: give a longer "
                   "--refill-every-m\n",
                   rt::kMaxDrawStops);
      return 2;
    }
    rp.stops.at[rp.stops.count++] = {static_cast<int>(k), !change};
    since_m = 0;  // a new pen is a full one
  }
  return 0;
}

// The stops, as the plan's estimate lists them: the pen each wants, after which stroke.
void print_stops(const RunPlan& rp) {
  const motion::Plan& plan = rp.plan;
  if (!plan.pens.empty())
    std::printf("sketchd: %s starts with %s\n", rp.stroke_base > 0 ? "this run" : "the drawing",
                plan.pen_label(plan.strokes.front().pen).c_str());
  if (rp.stops.count == 0) return;
  int changes = 0;
  for (std::size_t k = 0; k < rp.stops.count; ++k) changes += !rp.stops.at[k].refill;
  std::printf("sketchd: %zu stops for the operator (%d pen changes, %zu refills):", rp.stops.count,
              changes, rp.stops.count - static_cast<std::size_t>(changes));
  for (std::size_t k = 0; k < rp.stops.count && k < 12; ++k) {
    const rt::DrawStop& s = rp.stops.at[k];
    const int next = s.after_stroke + 1;
    std::printf("%s after stroke %d, %s", k == 0 ? "" : ";", rp.stroke_base + s.after_stroke + 1,
                s.refill ? "refill" : plan.pen_label(plan.strokes[next].pen).c_str());
  }
  std::printf("%s\n", rp.stops.count > 12 ? "; ..." : "");
}

}  // namespace

int prepare_run_plan(const SketchdOptions& o, const config::RobotConfig& cfg, RunPlan& rp) {
  if (o.touch_off) {
    rp.plan = touch_off_plan(cfg, o.touch_points_m, rp.probe);
    rp.probe.travel_m_s = cfg.motion.travel_speed_m_s;
  } else {
    config::Diagnostics pdiag(o.plan_path);
    auto plan = motion::load_plan(o.plan_path, pdiag);
    if (!plan) {
      std::fputs(pdiag.format_all().c_str(), stderr);
      return 1;
    }
    rp.plan = std::move(*plan);
  }
  rp.plan_hash = o.touch_off ? "" : file_hash(o.plan_path);
  rp.config_hash = file_hash(o.config_path);
  rp.strokes = static_cast<int>(rp.plan.strokes.size());
  rp.full = rp.plan;
  if (!o.resume_path.empty())
    if (int rc = resume(o, rp)) return rc;
  auto geometry = motion::path_geometry(cfg);
  if (!geometry) {
    std::fprintf(stderr, "%s: %s\n", cfg.source_file.c_str(), geometry.error().c_str());
    return 1;
  }
  rp.geometry = std::move(*geometry);
  if (o.dry_run) {
    // The whole plan one lift higher: strokes at the pen-up height, hops at twice it. Only the
    // path moves; the set-up (and a simulator's table) stays where it is.
    rp.geometry->drawing_height_m += rp.geometry->lift_m;
    std::printf("sketchd: dry run: every stroke %.1f mm above the paper, never touching it\n",
                rp.geometry->lift_m * 1e3);
  }
  auto path = motion::TimedPath::build(rp.plan, cfg.motion, *rp.geometry);
  if (!path) {
    std::fprintf(stderr, "%s: %s\n", rp.plan.source_file.c_str(), path.error().c_str());
    return 1;
  }
  rp.path = std::move(*path);
  return plan_stops(o, rp);
}

int check_run_plan(const SketchdOptions& o, const config::RobotConfig& cfg, const RunPlan& rp) {
  const auto pf = motion::preflight(rp.plan, *rp.path, *rp.geometry, cfg.loop.period_s);
  if (!pf) {
    std::fprintf(stderr, "sketchd: preflight failed: %s\n", pf.error().c_str());
    return 1;
  }
  if (o.touch_off) {
    if (Result<> r = check_touch_off(cfg, rp.probe); !r) {
      std::fprintf(stderr, "%s: %s\n", cfg.source_file.c_str(), r.error().c_str());
      return 1;
    }
    if (int rc = check_touch_off_reach(rp)) return rc;
  }
  if (int rc = check_rest(cfg, rp)) return rc;
  char accel[64] = "";
  if (pf->peak_accel_ratio > 0)
    std::snprintf(accel, sizeof accel, ", acceleration %.0f %%", pf->peak_accel_ratio * 100);
  std::printf(
      "%s: %zu strokes, %zu points; path %.2f s, pen down %.1f mm, pen up %.1f mm; preflight ok "
      "(%zu samples, peak joint speed %.0f %% of its limit%s)\n",
      rp.plan.source_file.c_str(), rp.plan.strokes.size(), rp.plan.point_count(),
      rp.path->duration_s(), rp.path->pen_down_length_m() * 1e3, rp.path->pen_up_length_m() * 1e3,
      pf->samples, pf->peak_speed_ratio * 100, accel);
  print_stops(rp);
  return 0;
}

}  // namespace sketchbot::tools
