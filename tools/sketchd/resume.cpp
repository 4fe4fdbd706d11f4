#include "sketchd/resume.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "sketchbot/rt/run_stats.hpp"

namespace sketchbot::tools {

std::string text_hash(std::string_view bytes) {
  std::uint64_t h = 0xcbf29ce484222325ull;
  for (const char c : bytes) {
    h ^= static_cast<unsigned char>(c);
    h *= 0x100000001b3ull;
  }
  char out[17];
  std::snprintf(out, sizeof out, "%016llx", static_cast<unsigned long long>(h));
  return out;
}

std::string file_hash(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return "";
  const std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  return text_hash(bytes);
}

Result<ResumePoint> read_resume(const std::string& stats_path) {
  Result<rt::RunStats> stats = rt::RunStats::load(stats_path);
  if (!stats) return Error{stats.error()};
  if (!stats->progress) {
    return fail(
        stats_path +
        ": no \"progress\" block: not the stats of a sketchd run that drew (a touch-off's)");
  }
  ResumePoint r = *stats->progress;
  // The stroke the pen left is the one after those drawn whole.
  if (r.in_stroke) r.completed_strokes = r.in_stroke->stroke;
  if (r.dry_run) {
    return fail(stats_path +
                ": the stats of a dry run (--dry-run): it drew one lift above the paper and "
                "inked nothing, so there is nothing to continue; draw the plan without --resume");
  }
  if (r.completed_strokes > r.strokes) {
    return fail(stats_path + ": progress: completed_strokes " +
                std::to_string(r.completed_strokes) + " is more than the plan's " +
                std::to_string(r.strokes) + " strokes");
  }
  return r;
}

Result<Remaining> remaining_plan(const motion::Plan& plan, const ResumePoint& at) {
  const int n = static_cast<int>(plan.strokes.size());
  if (at.strokes != n) {
    return fail("the stats are of a plan of " + std::to_string(at.strokes) +
                " strokes; this one has " + std::to_string(n));
  }
  if (at.finished || at.completed_strokes >= n)
    return fail("the drawing was finished: nothing is left");
  Remaining out;
  out.plan = plan;
  out.plan.strokes.assign(plan.strokes.begin() + at.completed_strokes, plan.strokes.end());
  out.first_stroke = at.completed_strokes;
  if (!at.in_stroke) return out;
  const ResumePoint::InStroke& in = *at.in_stroke;
  motion::Stroke& st = out.plan.strokes.front();
  const int last = static_cast<int>(st.points_m.size()) - 1;
  if (in.point < 0 || in.point > last) {
    return fail("the stats left stroke " + std::to_string(at.completed_strokes + 1) +
                " at its point " + std::to_string(in.point) + ", which it does not have");
  }
  // The pen was on the piece starting at `point` (an arc: around its corner, so the pieces on
  // either side of it): the nearest point of those.
  double best = 1e300, best_u = 0;
  int best_j = -1;
  for (int j = std::max(0, in.point - 1); j <= std::min(in.point, last - 1); ++j) {
    const auto& a = st.points_m[static_cast<std::size_t>(j)];
    const auto& b = st.points_m[static_cast<std::size_t>(j + 1)];
    const double dx = b[0] - a[0], dy = b[1] - a[1];
    const double len2 = dx * dx + dy * dy;
    double u = len2 > 0 ? ((in.x_m - a[0]) * dx + (in.y_m - a[1]) * dy) / len2 : 0.0;
    u = std::clamp(u, 0.0, 1.0);
    const double d = std::hypot(a[0] + u * dx - in.x_m, a[1] + u * dy - in.y_m);
    if (d < best) {
      best = d;
      best_j = j;
      best_u = u;
    }
  }
  if (best_j < 0) return out;  // a one-point stroke: drawn again whole
  out.seam_offset_m = best;
  if (best > 0.005) {
    return fail("the stats left stroke " + std::to_string(at.completed_strokes + 1) + " at (" +
                std::to_string(in.x_m) + ", " + std::to_string(in.y_m) + ") m, " +
                std::to_string(best * 1e3) + " mm from it: not this plan's point");
  }
  const auto& a = st.points_m[static_cast<std::size_t>(best_j)];
  const auto& b = st.points_m[static_cast<std::size_t>(best_j + 1)];
  const std::array<double, 2> seam{a[0] + best_u * (b[0] - a[0]), a[1] + best_u * (b[1] - a[1])};
  for (int j = 0; j < best_j; ++j) {
    const auto& p = st.points_m[static_cast<std::size_t>(j)];
    const auto& q = st.points_m[static_cast<std::size_t>(j + 1)];
    out.drawn_m += std::hypot(q[0] - p[0], q[1] - p[1]);
  }
  out.drawn_m += std::hypot(seam[0] - a[0], seam[1] - a[1]);
  // Every point after the seam, repeated ones too: the trimmed stroke's point i is the
  // original's i + point_offset (the timed path numbers pieces by their plan points).
  std::vector<std::array<double, 2>> rest;
  rest.push_back(seam);
  bool left = false;  // any length left after the seam
  for (int j = best_j + 1; j <= last; ++j) {
    const auto& p = st.points_m[static_cast<std::size_t>(j)];
    left = left || std::hypot(p[0] - seam[0], p[1] - seam[1]) > 1e-7;
    rest.push_back(p);
  }
  if (!left) {
    // The pen stopped at the stroke's end: it was drawn whole.
    out.plan.strokes.erase(out.plan.strokes.begin());
    ++out.first_stroke;
    out.drawn_m = 0;
    if (out.plan.strokes.empty()) return fail("the drawing was finished: nothing is left");
    return out;
  }
  st.points_m = std::move(rest);
  st.closed = false;
  out.point_offset = best_j;
  return out;
}

}  // namespace sketchbot::tools

namespace sketchbot::tools {

ResumePoint recorded_progress(const rt::Progress& run, int stroke_base, int point_offset,
                              const ResumePoint* resumed) {
  ResumePoint r;
  r.completed_strokes = run.completed;
  r.finished = run.finished;
  // The seam a resumed run was given: its plan's first stroke starts there.
  const ResumePoint::InStroke* seam =
      resumed != nullptr && resumed->in_stroke && resumed->completed_strokes == stroke_base
          ? &*resumed->in_stroke
          : nullptr;
  if (run.in_stroke && !run.finished) {
    // The first stroke of a resumed plan starts at the seam: its points are shifted.
    const bool first = seam != nullptr && run.completed == stroke_base;
    r.in_stroke = ResumePoint::InStroke{run.completed, run.point + (first ? point_offset : 0),
                                        run.x_m, run.y_m};
    return r;
  }
  // Nothing of the seam's stroke drawn in this run: the seam it was given still holds.
  if (!run.finished && seam != nullptr && run.completed == stroke_base) {
    r.in_stroke = ResumePoint::InStroke{run.completed, seam->point, seam->x_m, seam->y_m};
  }
  return r;
}

}  // namespace sketchbot::tools
