// The plan job: load → map onto the table → prepare (and fit the budget) → compare → preflight.
// plan_job.hpp.
#include "sketchbot/vision/plan_job.hpp"

#include <opencv2/imgproc.hpp>

#include <Eigen/LU>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/motion/preflight.hpp"

namespace sketchbot::vision {

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

bool toned(TraceMode m) {
  return m == TraceMode::tone || m == TraceMode::portrait;
}

// Where the pen starts, in the table frame: the pen position of the joints' starting angles;
// nullopt when a driven joint has none.
std::optional<cv::Point2d> start_pose_on_table(const PlanRobot& robot,
                                               const motion::PathGeometry& g) {
  kinematics::DrivenJoints q = kinematics::DrivenJoints::Zero();
  const kinematics::JointLayout layout = robot.cfg.layout();
  for (std::size_t k = 0; k < 3; ++k) {
    const auto j = static_cast<std::size_t>(layout.driven[k]);
    if (j >= robot.start_angles.size() || !robot.start_angles[j]) return std::nullopt;
    q[static_cast<int>(k)] = *robot.start_angles[j];
  }
  const Eigen::Vector3d p = kinematics::fk(g.arm, q);
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(g.table_to_robot.a);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Vector3d t = lu.solve(p - g.table_to_robot.t);
  if (!t.allFinite()) return std::nullopt;
  return cv::Point2d(t.x(), t.y());
}

Result<PlanInput> load_input(const PlanRequest& r) {
  const auto t0 = Clock::now();
  PlanInput in;
  in.svg = is_svg_file(r.image);
  if (in.svg) {
    std::ifstream f(r.image, std::ios::binary);
    if (!f) return fail(r.image + ": cannot open: " + std::strerror(errno));
    in.svg_text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
  } else {
    Result<LoadedImage> loaded = load_grayscale(r.image, r.size_px);
    if (!loaded) return Error{loaded.error()};
    in.img = std::move(*loaded);
  }
  in.load_ms = ms_since(t0);
  return in;
}

// The region in the robot's table rectangle (centred, of the asked size) or where asked.
Result<PlanTarget> map_to_table(const PlanRequest& r) {
  PlanTarget tg;
  PrepareOptions& po = tg.po;
  po = r.prep;
  if (r.robot) {
    tg.robot = r.robot->cfg;
    auto g = motion::path_geometry(*tg.robot);
    if (!g) return fail(r.robot->name + ": " + g.error());
    tg.geometry = std::move(*g);
    const auto& t = tg.robot->table;
    kinematics::TableRegion region{t.x_min_m, t.x_max_m, t.y_min_m, t.y_max_m};
    if (r.region_mm) {
      const double w = (*r.region_mm)[0] * 1e-3, h = (*r.region_mm)[1] * 1e-3;
      if (w > t.x_max_m - t.x_min_m + 1e-12 || h > t.y_max_m - t.y_min_m + 1e-12) {
        char buf[300];
        std::snprintf(buf, sizeof buf,
                      "--region %gx%g mm does not fit the table rectangle of %s (%.1f x %.1f mm)",
                      (*r.region_mm)[0], (*r.region_mm)[1], r.robot->name.c_str(),
                      (t.x_max_m - t.x_min_m) * 1e3, (t.y_max_m - t.y_min_m) * 1e3);
        return fail(buf);
      }
      const double cx = 0.5 * (t.x_min_m + t.x_max_m), cy = 0.5 * (t.y_min_m + t.y_max_m);
      region = {cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2};
    }
    po.region = region;
    if (!r.home_mm) po.home_m = start_pose_on_table(*r.robot, *tg.geometry);
  } else {
    const std::array<double, 2> size = r.region_mm.value_or(std::array<double, 2>{150, 100});
    const std::array<double, 2> at = r.origin_mm.value_or(std::array<double, 2>{0, 0});
    po.region = {at[0] * 1e-3, (at[0] + size[0]) * 1e-3, at[1] * 1e-3, (at[1] + size[1]) * 1e-3};
  }
  if (r.home_mm) po.home_m = cv::Point2d((*r.home_mm)[0] * 1e-3, (*r.home_mm)[1] * 1e-3);
  if (r.retrace_auto) {
    // What a lift costs, as pen-down length, with these limits, lift and arm.
    const config::RobotConfig* cfg = tg.cfg();
    const auto be = retrace_break_even_m(cfg ? cfg->motion : config::MotionConfig{}, tg.g(),
                                         cfg ? cfg->table.pen_up_lift_m : 0.01,
                                         {0.5 * (po.region.x_min_m + po.region.x_max_m),
                                          0.5 * (po.region.y_min_m + po.region.y_max_m)});
    if (!be) return Error{be.error()};
    po.retrace_m = std::min(*be, kMaxRetraceM);
  }
  if (Result<> e = check(po); !e) return Error{e.error()};
  return tg;
}

// SVG: the page onto the region (as a picture's box), or at its actual size with its user
// origin at the region's top-left corner; flattened to the tolerance on the paper.
Result<kinematics::ImageToTable> read_drawing(const PlanRequest& r, PlanResult& res) {
  const auto t0 = Clock::now();
  const auto& rg = res.tg.po.region;
  auto map_of = [&](const SvgPage& page) -> Result<kinematics::ImageToTable> {
    if (r.actual_size) {
      if (!(page.mm_per_unit > 0))
        return fail("--actual-size: the root <svg> gives no absolute width and height");
      const double k = page.mm_per_unit * 1e-3;
      return kinematics::ImageToTable{k, -k, rg.x_min_m, rg.y_max_m};
    }
    return kinematics::ImageToTable::make({page.x, page.x + page.w, page.y, page.y + page.h}, rg,
                                          res.tg.po.fit, kinematics::VToTableY::decreasing);
  };
  SvgOptions so;
  so.layers = r.layers;
  so.tolerance = [&](const SvgPage& page) {
    const auto m = map_of(page);
    if (!m) return 0.0;
    return r.flatten_mm * 1e-3 / std::min(m->scale_x(), m->scale_y());
  };
  auto d = read_svg(res.in.svg_text, r.image, so);
  if (!d) return Error{d.error()};
  auto m = map_of(d->page);
  if (!m) return fail(r.image + ": " + m.error());
  if (r.actual_size) {
    for (const auto& l : d->lines)
      for (const auto& q : l.points) {
        const Eigen::Vector2d t = m->apply(q.x, q.y);
        if (t.x() < rg.x_min_m - 1e-9 || t.x() > rg.x_max_m + 1e-9 || t.y() < rg.y_min_m - 1e-9 ||
            t.y() > rg.y_max_m + 1e-9) {
          char buf[300];
          std::snprintf(buf, sizeof buf,
                        "%s: at its actual size the drawing reaches (%.1f, %.1f) mm, outside the "
                        "region; drop --actual-size to fit it",
                        r.image.c_str(), t.x() * 1e3, t.y() * 1e3);
          return fail(buf);
        }
      }
  }
  res.drawing = std::move(*d);
  res.in.load_ms += ms_since(t0);
  res.in.img.source_width = static_cast<int>(std::lround(res.drawing->page.w));
  res.in.img.source_height = static_cast<int>(std::lround(res.drawing->page.h));
  return *m;
}

// The tone self-check of a run on a picture.
void score(PlanRun& run, const cv::Mat& gray, const ViewOptions& view,
           const std::vector<cv::Rect>& faces) {
  const auto t0 = Clock::now();
  run.tone = tone_check(gray, run.prep.strokes, run.prep.map, faces, view);
  run.check_ms = ms_since(t0);
}

// With --compare: the same picture by the paper's method, the edge mode and (for tone and
// portraits) the reference hatching: 4 levels on a fixed 1 mm grid.
Result<> compare_runs(const plan_job::PrepareFn& from_image, const std::string& image_name,
                      const std::string& image, PlanResult& res) {
  const PrepareOptions& po = res.tg.po;
  PrepareOptions bo = po;
  bo.mode = TraceMode::border;
  bo.order = OrderMethod::none;
  auto b = plan_job::pipeline(from_image, bo, res, image_name);
  if (!b) return fail(image + ": the paper's method: " + b.error());
  res.paper = std::move(*b);
  const TraceMode main = res.main.prep.mode;
  if (main == TraceMode::ink || toned(main)) {
    PrepareOptions eo = po;
    eo.mode = TraceMode::centerline;
    auto c = plan_job::pipeline(from_image, eo, res, image_name);
    if (!c) return fail(image + ": the edge mode: " + c.error());
    res.edges = std::move(*c);
  }
  if (toned(main)) {
    const kinematics::ImageToTable& map = res.main.prep.map;
    const double m_per_px = std::sqrt(map.scale_x() * map.scale_y());
    const cv::Mat& gray = res.in.img.gray;
    const plan_job::PrepareFn grid = [&](const PrepareOptions& x) {
      return prepare_lines(grid_hatching(gray, m_per_px, 0.001, 4), map, x);
    };
    auto g = plan_job::pipeline(grid, po, res, image_name);
    if (!g) return fail(image + ": the reference hatching: " + g.error());
    res.grid = std::move(*g);
  }
  return ok();
}

// The main run (fitted into the budget), its tone self-check, and with --compare the others.
Result<> prepare_runs(const PlanRequest& r, PlanResult& res) {
  const std::string image_name = std::filesystem::path(r.image).filename().string();
  const plan_job::PrepareFn from_image = [&](const PrepareOptions& x) {
    return prepare(res.in.img.gray, x);
  };
  kinematics::ImageToTable svg_map;
  if (res.in.svg) {
    auto m = read_drawing(r, res);
    if (!m) return Error{m.error()};
    svg_map = *m;
  }
  const plan_job::PrepareFn from_svg = [&](const PrepareOptions& x) {
    return prepare_pen_lines(res.drawing->lines, res.drawing->pens, res.drawing->line_pen, svg_map,
                             x);
  };
  auto main_run =
      plan_job::pipeline(res.in.svg ? from_svg : from_image, res.tg.po, res, image_name);
  if (!main_run) return fail(r.image + ": " + main_run.error());
  res.main = std::move(*main_run);
  if (!res.in.svg)
    if (Result<> f = plan_job::frame_portrait(r, from_image, image_name, res); !f) return f;
  res.fit.budget_s = r.time_budget_s;
  res.fit.full_s = res.main.time.total_s;
  if (r.time_budget_s > 0 && res.main.time.total_s > r.time_budget_s) {
    const Result<> f =
        toned(res.main.prep.mode)
            ? plan_job::fit_budget(r, from_image, image_name, res)
            : plan_job::fit_lines_budget(r, res.in.svg ? from_svg : from_image, image_name, res);
    if (!f) return f;
  }
  const std::vector<cv::Rect> faces = res.main.prep.face_boxes();
  if (!res.in.svg) score(res.main, res.in.img.gray, r.view, faces);
  if (!res.main.prep.faces.empty()) {
    auto read = check_faces_read(res.main.prep.strokes, res.main.prep.map, res.in.img.gray.size(),
                                 res.main.prep.faces, r.view.pen_width_m);
    if (read) res.main.faces_read = std::move(*read);
  }
  if (!res.in.svg &&
      (res.main.prep.mode == TraceMode::portrait || res.main.prep.mode == TraceMode::tone)) {
    const cv::Mat seen = seen_drawing(res.main.prep.strokes, res.main.prep.map,
                                      res.in.img.gray.size(), r.view.pen_width_m);
    const cv::Mat& photo = res.in.img.source.empty() ? res.in.img.gray : res.in.img.source;
    auto w = witness_faces_read(seen, photo, res.in.img.gray.size());
    if (w) res.main.faces_witness = std::move(*w);
  }
  if (!r.compare) return ok();
  if (Result<> c = compare_runs(from_image, image_name, r.image, res); !c) return c;
  for (std::optional<PlanRun>* x : {&res.paper, &res.edges, &res.grid})
    if (*x) score(**x, res.in.img.gray, r.view, faces);
  return ok();
}

}  // namespace

double PlanRun::home_travel_m() const {
  return plan.strokes.empty()
             ? 0.0
             : std::hypot(plan.strokes.front().points_m.front()[0] - prep.home_m.x,
                          plan.strokes.front().points_m.front()[1] - prep.home_m.y);
}

bool is_svg_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".svg") return true;
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
  return looks_like_svg(head);
}

Result<> settle_request(PlanRequest& r) {
  ToneOptions& t = r.prep.tone;
  r.view.pen_width_m = t.pen_width_m;
  t.layer_cover = t.pen_width_m * 1e3 / r.hatch_pitch_mm;
  if (!(t.layer_cover <= 0.9) || !(t.layer_cover > 0.02)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "--hatch-pitch-mm %g with --pen-width-mm %g: the pitch must be %.3g to %.3g mm "
                  "(a layer covers 2 to 90 %% of the paper)",
                  r.hatch_pitch_mm, t.pen_width_m * 1e3, t.pen_width_m * 1e3 / 0.9,
                  t.pen_width_m * 1e3 / 0.02);
    return fail(buf);
  }
  return check(r.prep);
}

Result<> check_request(const PlanRequest& r, bool svg, bool preview) {
  if (svg && r.compare)
    return fail("--compare compares with the paper's method on a picture, not on SVG");
  if (svg && preview) return fail("--preview draws a picture beside its plan, not SVG");
  if (!svg && (r.actual_size || !r.layers.empty()))
    return fail("--actual-size and --layers are for SVG input");
  return ok();
}

namespace plan_job {

Result<PlanRun> pipeline(const PrepareFn& how, const PrepareOptions& po, const PlanResult& res,
                         const std::string& image_name) {
  auto prep = how(po);
  if (!prep) return Error{prep.error()};
  PlanRun run;
  run.prep = std::move(*prep);
  run.plan =
      to_plan(run.prep, po.region, image_name, res.in.img.source_width, res.in.img.source_height);
  if (res.frame && res.frame->cropped) {
    const cv::Rect& c = res.frame->crop;
    run.plan.source.crop_px = std::array<int, 4>{c.x, c.y, c.width, c.height};
  }
  const config::RobotConfig* cfg = res.tg.cfg();
  const config::MotionConfig limits = cfg ? cfg->motion : config::MotionConfig{};
  const double lift = cfg ? cfg->table.pen_up_lift_m : 0.01;
  auto path = plan_path(run.plan, limits, res.tg.g(), lift);
  if (!path) return Error{path.error()};
  run.path = std::move(*path);
  run.time = estimate_time(*run.path, res.tg.g() != nullptr);
  run.coverage = edge_coverage(run.prep);
  run.retraced_m = retraced_length_m(run.plan);
  for (const auto& s : run.plan.strokes) {
    run.points += static_cast<int>(s.points_m.size());
    run.closed += s.closed;
  }
  return run;
}

}  // namespace plan_job

Result<PlanResult> run_plan_job(const PlanRequest& r) {
  PlanResult res;
  auto in = load_input(r);
  if (!in) return Error{in.error()};
  res.in = std::move(*in);
  auto tg = map_to_table(r);
  if (!tg) return Error{tg.error()};
  res.tg = std::move(*tg);
  res.tg.po.face_source = res.in.img.source;  // faces are found at the source's resolution
  if (Result<> p = prepare_runs(r, res); !p) return Error{p.error()};
  if (res.tg.robot) {
    // The plan must be drawable: the same check sketchd makes before anything moves.
    const auto pf = motion::preflight(res.main.plan, *res.main.path, *res.tg.geometry,
                                      res.tg.robot->loop.period_s);
    if (!pf)
      return fail("the plan fails sketchd's preflight with " + r.robot->name + ": " + pf.error());
  }
  return res;
}

std::string plan_file_text(const PlanResult& res) {
  const motion::Plan& plan = res.main.plan;
  return "# prepared by sketch-plan from " + plan.source.image + " (" +
         to_string(res.main.prep.mode) + ", order " + to_string(res.tg.po.order) + ")\n" +
         motion::plan_to_yaml(plan);
}

Result<> check(const PlanOutputs& out) {
  const std::string* outs[] = {&out.plan, &out.svg, &out.stats, &out.preview};
  for (std::size_t i = 0; i < std::size(outs); ++i)
    for (std::size_t j = i + 1; j < std::size(outs); ++j)
      if (!outs[i]->empty() && *outs[i] == *outs[j])
        return fail("two outputs go to the same file " + *outs[i]);
  return ok();
}

Result<std::vector<std::pair<std::string, std::string>>> plan_output_files(const PlanRequest& r,
                                                                           const PlanResult& res,
                                                                           const PlanOutputs& out) {
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back(out.plan, plan_file_text(res));
  const motion::Plan& plan = res.main.plan;
  if (!out.svg.empty())
    files.emplace_back(out.svg, plan_svg(plan, res.tg.po.region, res.main.prep.home_m,
                                         "sketch-plan: " + plan.source.image));
  if (!out.stats.empty()) files.emplace_back(out.stats, plan_report_json(r, res));
  if (!out.preview.empty()) {
    std::string png =
        preview_png(res.in.img.gray, res.main.prep.strokes, res.main.prep.map, r.view.pen_width_m);
    if (png.empty()) return fail(out.preview + ": the preview could not be encoded");
    files.emplace_back(out.preview, std::move(png));
  }
  return files;
}

}  // namespace sketchbot::vision
