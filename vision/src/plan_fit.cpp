// The time budget's fit: tone and portrait plans thinned until sketchd's estimate fits.
// plan_job.hpp.
#include <chrono>
#include <cmath>

#include "sketchbot/vision/plan_job.hpp"

namespace sketchbot::vision::plan_job {

namespace {

using Clock = std::chrono::steady_clock;

// The time is nearly linear in the tone's scale: secant steps towards 98.5 % of the budget,
// kept inside the bracket [lo fits, hi does not]; done within 3 % under the budget. The time
// steps where a hatch layer starts over a wide flat area: up to 14 tries narrow such a step.
template <class Attempt>
std::optional<PlanRun> thin_tone(double budget, double whole_s, double min_length_m,
                                 const Attempt& attempt, BudgetFit& f) {
  std::optional<PlanRun> best;
  const double goal = 0.985 * budget;
  double lo = 0, hi = 1;
  double s0 = 1, t0s = whole_s, s = std::clamp(goal / t0s, 0.02, 0.98);
  for (int i = 0; i < 14; ++i) {
    auto r = attempt(s, min_length_m);
    if (!r) {  // nothing left to draw at this scale
      lo = s;
      s = 0.5 * (lo + hi);
      continue;
    }
    const double t = r->time.total_s;
    if (t <= budget) {
      lo = s;
      best = std::move(*r);
      f.scale = s;
      if (t >= 0.97 * budget) break;
    } else {
      hi = s;
    }
    double next =
        std::abs(t - t0s) > 1e-6 ? s + (goal - t) * (s - s0) / (t - t0s) : 0.5 * (lo + hi);
    if (!(next > lo && next < hi)) next = 0.5 * (lo + hi);
    s0 = s;
    t0s = t;
    s = next;
    if (hi - lo < 0.005) break;
  }
  return best;
}

// No tone fits: the salient lines alone, the shortest dropped (bisecting on the length) until
// they fit.
template <class Attempt>
std::optional<PlanRun> drop_short_lines(double budget, double min_length_m, const Attempt& attempt,
                                        BudgetFit& f) {
  std::optional<PlanRun> best;
  double a = min_length_m, b = 0.1;
  for (int i = 0; i < 8; ++i) {
    const double m = i == 0 ? a : 0.5 * (a + b);
    auto r = attempt(0, m);
    if (r && r->time.total_s <= budget) {
      best = std::move(*r);
      f.scale = 0;
      f.salient_min_mm = m * 1e3;
      b = m;
      if (i == 0) break;
    } else {
      a = m;
    }
  }
  return best;
}

// The options of the fit's tries: the main run's mode and faces.
PrepareOptions fit_options(const PlanResult& res) {
  PrepareOptions q = res.tg.po;
  q.mode = res.main.prep.mode;
  q.faces_given = res.main.prep.faces;
  return q;
}

// The fit's end: its time, and the fitted run in place of the main one (its reasons and the
// preparation's own times kept); with none, the error saying how long `whole` takes.
Result<> adopt(const PlanRequest& r, std::optional<PlanRun>& best, const char* whole,
               const char* why, Clock::time_point t0, PlanResult& res) {
  BudgetFit& f = res.fit;
  f.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!best) {
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "%s: no plan fits --time-budget %g s (%s takes %.0f s%s); give a longer budget",
                  r.image.c_str(), r.time_budget_s, whole, f.full_s, why);
    return fail(buf);
  }
  best->prep.mode_reason = res.main.prep.mode_reason;
  best->prep.faces_note = res.main.prep.faces_note;
  best->prep.ms = res.main.prep.ms;  // the preparation's own times; the fit's are f.ms
  res.main = std::move(*best);
  return ok();
}

}  // namespace

Result<> fit_lines_budget(const PlanRequest& r, const PrepareFn& how, const std::string& image_name,
                          PlanResult& res) {
  const auto t0 = Clock::now();
  BudgetFit& f = res.fit;
  f.fitted = true;
  PrepareOptions q = fit_options(res);
  // The shortest strokes dropped, bisecting on the length kept: the shape's long lines stay.
  std::optional<PlanRun> best;
  double a = q.min_length_m, b = 0.2;
  for (int i = 0; i < 12 && b - a > 1e-4; ++i) {
    const double m = 0.5 * (a + b);
    q.min_length_m = m;
    ++f.tries;
    auto run = pipeline(how, q, res, image_name);
    if (!run) {  // nothing left this long: keep shorter ones
      b = m;
    } else if (run->time.total_s <= r.time_budget_s) {
      best = std::move(*run);
      f.lines_min_mm = m * 1e3;
      b = m;
      if (best->time.total_s >= 0.97 * r.time_budget_s) break;
    } else {
      a = m;
    }
  }
  char buf[96];
  std::snprintf(buf, sizeof buf, "the strokes shorter than %.1f mm", f.lines_min_mm);
  if (best) f.dropped = buf;
  return adopt(r, best, "the whole drawing", ", even its longest strokes alone are over it", t0,
               res);
}

Result<> fit_budget(const PlanRequest& r, const PrepareFn& from_image,
                    const std::string& image_name, PlanResult& res) {
  const auto t0 = Clock::now();
  BudgetFit& f = res.fit;
  f.fitted = true;
  PrepareOptions q = fit_options(res);
  auto attempt = [&](double s, double min_len) -> Result<PlanRun> {
    q.tone.scale = s;
    q.lines.min_length_m = min_len;
    ++f.tries;
    return pipeline(from_image, q, res, image_name);
  };
  const double min_length_m = res.tg.po.lines.min_length_m;
  std::optional<PlanRun> best =
      thin_tone(r.time_budget_s, res.main.time.total_s, min_length_m, attempt, f);
  if (!best && q.mode == TraceMode::portrait)
    best = drop_short_lines(r.time_budget_s, min_length_m, attempt, f);
  // The features alone are over the budget (a large group): less of each face, every face
  // kept, before giving up.
  for (FeatureDetail d : {FeatureDetail::reduced, FeatureDetail::least}) {
    if (best || q.mode != TraceMode::portrait || !q.features) break;
    q.feature_detail = d;
    f.features = d;
    best = drop_short_lines(r.time_budget_s, min_length_m, attempt, f);
  }
  char buf[256];
  if (f.features != FeatureDetail::full && best)
    std::snprintf(buf, sizeof buf,
                  "all of the tone, the salient lines shorter than %.1f mm, and of the faces "
                  "all but %s",
                  f.salient_min_mm,
                  f.features == FeatureDetail::reduced
                      ? "their jaws, brows, eye openings, lips' parting and hairlines"
                      : "their jaws, eye openings and lips' parting");
  else if (f.salient_min_mm > 0)
    std::snprintf(buf, sizeof buf, "all of the tone, and the salient lines shorter than %.1f mm",
                  f.salient_min_mm);
  else
    std::snprintf(buf, sizeof buf, "%.0f %% of the tone's darkness", 100 * (1 - f.scale));
  if (best) f.dropped = buf;
  const bool faces = q.mode == TraceMode::portrait && q.features;
  return adopt(r, best, "the whole tone",
               faces ? ", and the least of the faces' features alone is over it" : "", t0, res);
}

}  // namespace sketchbot::vision::plan_job
