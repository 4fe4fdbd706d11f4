// sketch-plan: offline stroke preparation. Image → edges → strokes → ordered stroke plan in the
// table frame, with an SVG preview and statistics. docs/sketch-plan.md.
#include <malloc.h>

#include <Eigen/LU>
#include <cerrno>
#include <charconv>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <optional>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/kinematics/fk.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/preflight.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/plan_output.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "sketchbot/vision/svg_input.hpp"
#include "sketchbot/vision/tone_check.hpp"

namespace {

using namespace sketchbot;

constexpr const char* kUsage = R"(usage: sketch-plan IMAGE|DRAWING.svg -o PLAN.yaml [options]

Prepares a stroke plan for sketchd from a picture: the centreline of its ink lines (line art,
text) or its Canny edges (photos), each traced once (or the paper's border following),
simplified, merged, ordered to cut pen-up travel, and mapped onto the drawing region of the
table. Prints statistics. docs/sketch-plan.md.

output
  -o, --output PLAN.yaml   the stroke plan (docs/plan-format.md)
  --svg FILE               an SVG preview in millimetres (pen-down and pen-up layers)
  --preview FILE.png       the drawing as the pen will draw it (its width, at the real
                           size) beside the picture
  --stats FILE.json        the statistics as JSON
  --quiet                  print nothing on success
robot set-up and region
  --config C               a robot config: the region is its table rectangle, the time
                           estimate uses its motion limits and joint speeds, the pen starts
                           where its joints start (the simulator's initial or the hold
                           angles), and the plan must pass sketchd's preflight
  --region WxH             the region's size in mm (default 150x100, the paper's; with
                           --config: centred in the table rectangle)
  --origin X,Y             the region's lower-left corner in mm (default 0,0; not with --config)
  --stretch                fill the region (the paper's map) instead of keeping the aspect
  --home X,Y               where the pen starts, in mm in the table frame
image, ink and edges
  --size PX                scale the image so its longer side is PX (default 300, the paper's;
                           0 keeps it as it is)
  --blur SIGMA             Gaussian blur before Canny, in pixels (default 1.4; 0 = none)
  --canny LOW,HIGH         Canny thresholds (default: automatic, see the docs)
SVG input (an .svg file, or one that starts like SVG)
  --flatten MM             curves at most this far from their polylines (default 0.1)
  --layers A,B             only these top-level layers, by id or inkscape:label (default:
                           every visible one)
  --actual-size            draw at the SVG's own size, its origin at the region's top-left
                           corner (default: fit its page onto the region, as a picture)
strokes
  --mode auto|ink|centerline|border|tone|portrait
                           ink: the centreline of the dark lines, each once (line art,
                           text); centerline: each Canny edge once (photos); border: the
                           paper's border following; tone: the picture's tone as hatching;
                           portrait: its salient lines, then the tone, faces first (found
                           with opencv-data's cascades, or $SKETCHBOT_CASCADES; without a
                           face, tone); auto (default) picks ink for line art (bold line
                           art filled, see --fill), portrait for a photo with a face, else
                           centerline, and says why
tone and portraits
  --time-budget S          the estimated drawing time must fit S seconds (default 600;
                           0 = no limit): tone and portrait modes thin their tone (and
                           then their shortest lines) until it does, other modes warn
  --pen-width-mm W         the pen's line width (default 0.5): the hatching's pitch, the
                           preview and the tone self-check
  --tone-layers N          hatch layers at most, 1-6 (default 6)
  --hatch-pitch-mm P       every hatch layer's pitch (default 1.2: a 0.5 mm pen covers
                           42 % of the paper per layer)
  --view-blur-mm MM        the self-check blurs the picture and the drawing by this
                           Gaussian before comparing them (default 1.0)
  --face-highlights SHARE  portrait: the lightest SHARE of each face is left as paper, not
                           hatched, so that its features read (default 0.5; 0 = hatched
                           as the rest)
  --ink-threshold otsu|N   ink below N on the flattened picture (default otsu)
  --fill auto|on|off       ink mode: fill the ink wider than two pens with lines a pen
                           apart, and outline it (default auto: for bold line art, which
                           auto then draws in ink mode instead of by its edges)
  --paper auto|PX          the disc that finds the paper's shading, in px, removed before
                           the threshold (default auto, 5 % of the longer side; 0 = none)
  --smooth N               smoothing passes over the traced pixel chains (default 2)
  --simplify MM            Douglas-Peucker tolerance (default 0.25)
  --min-length MM          drop strokes shorter than this (default 0.5)
  --join MM                join stroke ends this close (default 0.5; 0 = never)
  --retrace auto|MM        route each part as a postman tour: pair its odd junctions by
                           paths up to this long, drawn twice instead of lifting the pen
                           (default auto: what a lift costs under the time model; 0 = never)
  --order none|greedy|two-opt   stroke order (default two-opt)
  --no-seams               enter loops only at their first point
  --two-opt-budget N       2-opt move evaluations at most (default 4000000)
  --compare                also prepare the paper's method (border, order as found) and
                           report how the two compare; for a picture also the edge mode and
                           the reference hatching (4 levels on a 1 mm grid), with their
                           tone self-checks
)";

struct Options {
  std::string image, output, svg, stats, config, preview;
  double time_budget_s = 600;
  double hatch_pitch_mm = 1.2;
  vision::ViewOptions view;
  std::optional<std::array<double, 2>> region_mm, origin_mm, home_mm;
  int size_px = 300;
  bool quiet = false, compare = false;
  bool retrace_auto = true;  ///< the retrace limit from the time model
  double flatten_mm = 0.1;   ///< SVG curves: at most this far from the polyline, on the paper
  std::vector<std::string> layers;
  bool actual_size = false;
  vision::PrepareOptions prep;
};

bool parse_double(std::string_view s, double& out) {
  const char* end = s.data() + s.size();
  auto [p, ec] = std::from_chars(s.data(), end, out);
  return ec == std::errc() && p == end && std::isfinite(out);
}

bool parse_pair(std::string_view s, char sep, std::array<double, 2>& out) {
  std::size_t at = s.find(sep);
  if (sep == 'x' && at == std::string_view::npos) at = s.find('X');
  if (at == std::string_view::npos) return false;
  return parse_double(s.substr(0, at), out[0]) && parse_double(s.substr(at + 1), out[1]);
}

Result<Options> parse_args(const std::vector<std::string_view>& args, bool& help) {
  Options o;
  auto need = [&](std::size_t& i, std::string_view flag) -> Result<std::string_view> {
    if (i + 1 >= args.size()) {
      return fail(std::string(flag) + " needs a value");
    }
    return args[++i];
  };
  auto bad = [&](std::string_view flag, std::string_view v, const char* what) {
    return fail(std::string(flag) + ": '" + std::string(v) + "' is not " + what);
  };
  for (std::size_t i = 0; i < args.size(); ++i) {
    const std::string_view a = args[i];
    if (a == "-h" || a == "--help") {
      help = true;
      return o;
    }
    if (a == "--quiet") {
      o.quiet = true;
    } else if (a == "--compare") {
      o.compare = true;
    } else if (a == "--stretch") {
      o.prep.fit = kinematics::FitMode::stretch;
    } else if (a == "--actual-size") {
      o.actual_size = true;
    } else if (a == "--layers") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      std::string_view rest = *v;
      while (!rest.empty()) {
        const std::size_t c = rest.find(',');
        const std::string_view one = rest.substr(0, c);
        if (one.empty()) return bad(a, *v, "a comma-separated list of layer ids or labels");
        o.layers.emplace_back(one);
        rest = c == std::string_view::npos ? std::string_view{} : rest.substr(c + 1);
      }
      if (o.layers.empty()) return bad(a, *v, "a comma-separated list of layer ids or labels");
    } else if (a == "--flatten") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      double x = 0;
      if (!parse_double(*v, x) || !(x >= 0.001) || x > 5)
        return bad(a, *v, "a number of mm in [0.001, 5]");
      o.flatten_mm = x;
    } else if (a == "--no-seams") {
      o.prep.seams = false;
    } else if (a == "-o" || a == "--output" || a == "--svg" || a == "--stats" || a == "--config" ||
               a == "--preview") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      if (v->empty()) return bad(a, *v, "a file name");
      (a == "--svg"       ? o.svg
       : a == "--stats"   ? o.stats
       : a == "--config"  ? o.config
       : a == "--preview" ? o.preview
                          : o.output) = std::string(*v);
    } else if (a == "--time-budget" || a == "--pen-width-mm" || a == "--view-blur-mm" ||
               a == "--tone-layers" || a == "--hatch-pitch-mm" || a == "--face-highlights") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      double x = 0;
      if (!parse_double(*v, x)) return bad(a, *v, "a number");
      if (a == "--time-budget") {
        if (x < 0 || x > 1e6) return bad(a, *v, "a number of seconds in [0, 1000000]");
        o.time_budget_s = x;
      } else if (a == "--pen-width-mm") {
        if (!(x >= 0.1) || x > 5) return bad(a, *v, "a width in [0.1, 5] mm");
        o.prep.tone.pen_width_m = o.view.pen_width_m = x * 1e-3;
      } else if (a == "--hatch-pitch-mm") {
        if (!(x >= 0.2) || x > 20) return bad(a, *v, "a pitch in [0.2, 20] mm");
        o.hatch_pitch_mm = x;
      } else if (a == "--view-blur-mm") {
        if (!(x >= 0) || x > 20) return bad(a, *v, "a blur in [0, 20] mm");
        o.view.blur_m = x * 1e-3;
      } else if (a == "--face-highlights") {
        if (!(x >= 0) || x > 1) return bad(a, *v, "a share in [0, 1]");
        o.prep.tone.face_highlights = x;
      } else {
        if (x != std::floor(x) || x < 1 || x > vision::kMaxLayers)
          return bad(a, *v, "an integer in [1, 6]");
        o.prep.tone.layers = static_cast<int>(x);
      }
    } else if (a == "--region" || a == "--origin" || a == "--home") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      std::array<double, 2> xy{};
      const bool size = a == "--region";
      if (!parse_pair(*v, size ? 'x' : ',', xy))
        return bad(a, *v, size ? "WxH in mm (e.g. 150x100)" : "X,Y in mm (e.g. 10,20)");
      if (size && !(xy[0] > 0 && xy[1] > 0)) {
        return fail("--region: the region has zero or negative size (" + std::string(*v) + " mm)");
      }
      (size ? o.region_mm : a == "--origin" ? o.origin_mm : o.home_mm) = xy;
    } else if (a == "--canny") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      std::array<double, 2> lh{};
      if (!parse_pair(*v, ',', lh) || !(lh[0] > 0) || !(lh[1] >= lh[0]))
        return bad(a, *v, "LOW,HIGH with 0 < LOW <= HIGH");
      o.prep.edges.low = lh[0];
      o.prep.edges.high = lh[1];
    } else if (a == "--mode") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      if (*v == "auto")
        o.prep.mode = vision::TraceMode::automatic;
      else if (*v == "ink")
        o.prep.mode = vision::TraceMode::ink;
      else if (*v == "centerline")
        o.prep.mode = vision::TraceMode::centerline;
      else if (*v == "border")
        o.prep.mode = vision::TraceMode::border;
      else if (*v == "tone")
        o.prep.mode = vision::TraceMode::tone;
      else if (*v == "portrait")
        o.prep.mode = vision::TraceMode::portrait;
      else
        return bad(a, *v, "auto, ink, centerline, border, tone or portrait");
    } else if (a == "--ink-threshold" || a == "--paper") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      const bool thr = a == "--ink-threshold";
      long long n = 0;
      auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
      if (thr && *v == "otsu")
        o.prep.ink.threshold = -1;
      else if (!thr && *v == "auto")
        o.prep.ink.background_px = -1;
      else if (ec != std::errc() || p != v->data() + v->size() || n < 0 || n > 255)
        return bad(a, *v,
                   thr ? "otsu or an integer in [0, 255]" : "auto or an integer in [0, 255]");
      else
        (thr ? o.prep.ink.threshold : o.prep.ink.background_px) = static_cast<int>(n);
    } else if (a == "--fill") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      if (*v == "auto")
        o.prep.fill_ink = -1;
      else if (*v == "on")
        o.prep.fill_ink = 1;
      else if (*v == "off")
        o.prep.fill_ink = 0;
      else
        return bad(a, *v, "auto, on or off");
    } else if (a == "--order") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      if (*v == "none")
        o.prep.order = vision::OrderMethod::none;
      else if (*v == "greedy")
        o.prep.order = vision::OrderMethod::greedy;
      else if (*v == "two-opt")
        o.prep.order = vision::OrderMethod::two_opt;
      else
        return bad(a, *v, "none, greedy or two-opt");
    } else if (a == "--size" || a == "--smooth" || a == "--two-opt-budget") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      long long n = 0;
      auto [p, ec] = std::from_chars(v->data(), v->data() + v->size(), n);
      const long long max = a == "--size" ? 20000 : a == "--smooth" ? 20 : 1'000'000'000'000LL;
      if (ec != std::errc() || p != v->data() + v->size() || n < 0 || n > max)
        return bad(a, *v, ("an integer in [0, " + std::to_string(max) + "]").c_str());
      if (a == "--size")
        o.size_px = static_cast<int>(n);
      else if (a == "--smooth")
        o.prep.smooth_passes = static_cast<int>(n);
      else
        o.prep.two_opt_budget = n;
    } else if (a == "--blur" || a == "--simplify" || a == "--min-length" || a == "--join" ||
               a == "--retrace") {
      auto v = need(i, a);
      if (!v) return Error{v.error()};
      if (a == "--retrace" && *v == "auto") {
        o.retrace_auto = true;
        continue;
      }
      double x = 0;
      if (!parse_double(*v, x) || x < 0) return bad(a, *v, "a number >= 0");
      if (a == "--blur")
        o.prep.edges.blur_sigma_px = x;
      else if (a == "--simplify")
        o.prep.simplify_m = x * 1e-3;
      else if (a == "--min-length")
        o.prep.min_length_m = x * 1e-3;
      else if (a == "--join")
        o.prep.join_radius_m = x * 1e-3;
      else {
        o.prep.retrace_m = x * 1e-3;
        o.retrace_auto = false;
      }
    } else if (!a.empty() && a[0] == '-' && a != "-") {
      return fail("unknown option " + std::string(a) + " (see --help)");
    } else if (o.image.empty()) {
      o.image = std::string(a);
    } else {
      return fail("one image only (got '" + o.image + "' and '" + std::string(a) + "')");
    }
  }
  if (o.image.empty()) {
    return fail("no image given (see --help)");
  }
  if (o.output.empty()) {
    return fail("no output plan given: -o PLAN.yaml");
  }
  if (!o.config.empty() && o.origin_mm) {
    return fail("--origin and --config: with a config the region is placed in its table rectangle");
  }
  const std::vector<std::string> outs = {o.output, o.svg, o.stats, o.preview};
  for (std::size_t i = 0; i < outs.size(); ++i)
    for (std::size_t j = i + 1; j < outs.size(); ++j)
      if (!outs[i].empty() && outs[i] == outs[j]) {
        return fail("two outputs go to the same file " + outs[i]);
      }
  o.prep.tone.layer_cover = o.prep.tone.pen_width_m * 1e3 / o.hatch_pitch_mm;
  if (!(o.prep.tone.layer_cover <= 0.9) || !(o.prep.tone.layer_cover > 0.02)) {
    char buf[200];
    std::snprintf(buf, sizeof buf,
                  "--hatch-pitch-mm %g with --pen-width-mm %g: the pitch must be %.3g to %.3g mm "
                  "(a layer covers 2 to 90 %% of the paper)",
                  o.hatch_pitch_mm, o.prep.tone.pen_width_m * 1e3,
                  o.prep.tone.pen_width_m * 1e3 / 0.9, o.prep.tone.pen_width_m * 1e3 / 0.02);
    return fail(buf);
  }
  if (Result<> e = vision::check(o.prep); !e) {
    return fail(e.error());
  }
  return o;
}

using Clock = std::chrono::steady_clock;

// Where the pen starts, in the table frame: the pen position of the joints' starting angles
// (a simulated joint's initial angle, else its hold_rad); nullopt when a driven joint has neither.
std::optional<cv::Point2d> start_pose_on_table(const hal::backends::Setup& setup,
                                               const motion::PathGeometry& g) {
  kinematics::DrivenJoints q = kinematics::DrivenJoints::Zero();
  const auto start = hal::backends::start_angles(setup);
  const kinematics::JointLayout layout = setup.robot.layout();
  for (std::size_t k = 0; k < 3; ++k) {
    const std::optional<double>& a = start[static_cast<std::size_t>(layout.driven[k])];
    if (!a) return std::nullopt;
    q[static_cast<int>(k)] = *a;
  }
  const Eigen::Vector3d p = kinematics::fk(g.arm, q);
  const Eigen::FullPivLU<Eigen::Matrix3d> lu(g.table_to_robot.a);
  if (!lu.isInvertible()) return std::nullopt;
  const Eigen::Vector3d t = lu.solve(p - g.table_to_robot.t);
  if (!t.allFinite()) return std::nullopt;
  return cv::Point2d(t.x(), t.y());
}

struct Run {
  vision::Prepared prep;
  motion::Plan plan;
  std::optional<motion::TimedPath> path;  ///< as sketchd will run it (estimate and preflight)
  vision::TimeEstimate time;
  double coverage = 0;
  double retraced_m = 0;                  ///< pen-down length drawn a second time
  std::optional<vision::ToneCheck> tone;  ///< a picture's: the tone self-check
  double check_ms = 0;
  int points = 0, closed = 0;
};

using PrepareFn = std::function<Result<vision::Prepared>(const vision::PrepareOptions&)>;

Result<Run> run_pipeline(const PrepareFn& prepare, const vision::PrepareOptions& po,
                         const std::string& image_name, int src_w, int src_h,
                         const config::RobotConfig* cfg, const motion::PathGeometry* geometry) {
  auto prep = prepare(po);
  if (!prep) return Error{prep.error()};
  Run r;
  r.prep = std::move(*prep);
  r.plan = vision::to_plan(r.prep, po.region, image_name, src_w, src_h);
  const config::MotionConfig limits = cfg ? cfg->motion : config::MotionConfig{};
  const double lift = cfg ? cfg->table.pen_up_lift_m : 0.01;
  auto path = vision::plan_path(r.plan, limits, geometry, lift);
  if (!path) return Error{path.error()};
  r.path = std::move(*path);
  r.time = vision::estimate_time(*r.path, geometry != nullptr);
  r.coverage = vision::edge_coverage(r.prep);
  r.retraced_m = vision::retraced_length_m(r.plan);
  for (const auto& s : r.plan.strokes) {
    r.points += static_cast<int>(s.points_m.size());
    r.closed += s.closed;
  }
  return r;
}

// SVG by its extension or its first bytes.
bool is_svg_file(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  for (char& c : ext) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  if (ext == ".svg") return true;
  std::ifstream in(path, std::ios::binary);
  std::string head(4096, '\0');
  in.read(head.data(), static_cast<std::streamsize>(head.size()));
  head.resize(static_cast<std::size_t>(std::max<std::streamsize>(0, in.gcount())));
  return vision::looks_like_svg(head);
}

// ---- The steps of a run: load → map → prepare → preflight → write. Each prints its own
// failure and returns the exit code (0: go on).

// The picture (decoded) or the SVG text.
struct Input {
  bool svg = false;
  vision::LoadedImage img;
  std::string svg_text;
  double load_ms = 0;
};

int load_input(const Options& o, Input& in) {
  const auto t0 = Clock::now();
  in.svg = is_svg_file(o.image);
  if (in.svg) {
    std::ifstream f(o.image, std::ios::binary);
    if (!f) {
      std::fprintf(stderr, "sketch-plan: %s: cannot open: %s\n", o.image.c_str(),
                   std::strerror(errno));
      return 1;
    }
    in.svg_text.assign(std::istreambuf_iterator<char>(f), std::istreambuf_iterator<char>());
    if (o.compare) {
      std::fprintf(stderr,
                   "sketch-plan: --compare compares with the paper's method on a picture, "
                   "not on SVG\n");
      return 2;
    }
  } else {
    if (o.actual_size || !o.layers.empty()) {
      std::fprintf(stderr, "sketch-plan: --actual-size and --layers are for SVG input\n");
      return 2;
    }
    Result<vision::LoadedImage> loaded = vision::load_grayscale(o.image, o.size_px);
    if (!loaded) {
      std::fprintf(stderr, "sketch-plan: %s\n", loaded.error().c_str());
      return 1;
    }
    in.img = std::move(*loaded);
  }
  in.load_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return 0;
}

// Where the drawing goes: the set-up (if any), its geometry, and the preparation options with
// the region, the home position and the retrace limit filled in.
struct Target {
  std::optional<hal::backends::Setup> setup;
  std::optional<motion::PathGeometry> geometry;
  vision::PrepareOptions po;
  [[nodiscard]] const config::RobotConfig* cfg() const { return setup ? &setup->robot : nullptr; }
  [[nodiscard]] const motion::PathGeometry* g() const { return geometry ? &*geometry : nullptr; }
};

int map_to_table(const Options& o, Target& tg) {
  vision::PrepareOptions& po = tg.po;
  po = o.prep;
  if (!o.config.empty()) {
    tg.setup = tools::load_setup_or_report(o.config);
    if (!tg.setup) return 1;
    auto g = motion::path_geometry(tg.setup->robot);
    if (!g) {
      std::fprintf(stderr, "sketch-plan: %s: %s\n", o.config.c_str(), g.error().c_str());
      return 1;
    }
    tg.geometry = std::move(*g);
    const auto& t = tg.setup->robot.table;
    kinematics::TableRegion r{t.x_min_m, t.x_max_m, t.y_min_m, t.y_max_m};
    if (o.region_mm) {
      const double w = (*o.region_mm)[0] * 1e-3, h = (*o.region_mm)[1] * 1e-3;
      if (w > t.x_max_m - t.x_min_m + 1e-12 || h > t.y_max_m - t.y_min_m + 1e-12) {
        std::fprintf(stderr,
                     "sketch-plan: --region %gx%g mm does not fit the table rectangle of %s "
                     "(%.1f x %.1f mm)\n",
                     (*o.region_mm)[0], (*o.region_mm)[1], o.config.c_str(),
                     (t.x_max_m - t.x_min_m) * 1e3, (t.y_max_m - t.y_min_m) * 1e3);
        return 1;
      }
      const double cx = 0.5 * (t.x_min_m + t.x_max_m), cy = 0.5 * (t.y_min_m + t.y_max_m);
      r = {cx - w / 2, cx + w / 2, cy - h / 2, cy + h / 2};
    }
    po.region = r;
    if (!o.home_mm) po.home_m = start_pose_on_table(*tg.setup, *tg.geometry);
  } else {
    const std::array<double, 2> size = o.region_mm.value_or(std::array<double, 2>{150, 100});
    const std::array<double, 2> at = o.origin_mm.value_or(std::array<double, 2>{0, 0});
    po.region = {at[0] * 1e-3, (at[0] + size[0]) * 1e-3, at[1] * 1e-3, (at[1] + size[1]) * 1e-3};
  }
  if (o.home_mm) po.home_m = cv::Point2d((*o.home_mm)[0] * 1e-3, (*o.home_mm)[1] * 1e-3);
  if (o.retrace_auto) {
    // What a lift costs, as pen-down length, with these limits, lift and arm.
    const config::RobotConfig* cfg = tg.cfg();
    const auto be = vision::retrace_break_even_m(cfg ? cfg->motion : config::MotionConfig{}, tg.g(),
                                                 cfg ? cfg->table.pen_up_lift_m : 0.01,
                                                 {0.5 * (po.region.x_min_m + po.region.x_max_m),
                                                  0.5 * (po.region.y_min_m + po.region.y_max_m)});
    if (!be) {
      std::fprintf(stderr, "sketch-plan: %s\n", be.error().c_str());
      return 1;
    }
    po.retrace_m = std::min(*be, vision::kMaxRetraceM);
  }
  if (Result<> e = vision::check(po); !e) {
    std::fprintf(stderr, "sketch-plan: %s\n", e.error().c_str());
    return 1;
  }
  return 0;
}

// How a tone or portrait plan was fitted into the time budget.
struct BudgetFit {
  double budget_s = 0;        ///< 0: none
  double full_s = 0;          ///< the plan with the whole tone
  bool fitted = false;        ///< something was dropped to fit
  double scale = 1;           ///< the tone's darkness kept
  double salient_min_mm = 0;  ///< salient lines shorter than this dropped (0: none)
  int tries = 0;
  double ms = 0;
  std::string dropped;  ///< what was dropped, in words
};

// The plan, and with --compare the same picture by the paper's method, the edge mode and (for
// tone and portraits) the reference hatching.
struct Runs {
  Run main;
  std::optional<Run> paper, edges, grid;
  std::optional<vision::SvgDrawing> drawing;  ///< SVG input
  BudgetFit fit;
};

bool toned(vision::TraceMode m) {
  return m == vision::TraceMode::tone || m == vision::TraceMode::portrait;
}

// The tone self-check of a run on a picture.
void score(Run& r, const cv::Mat& gray, const vision::ViewOptions& view,
           const std::vector<cv::Rect>& faces) {
  const auto t0 = Clock::now();
  r.tone = vision::tone_check(gray, r.prep.strokes, r.prep.map, faces, view);
  r.check_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Thins the tone (its darkness scale, the faces' as the rest's) until the estimated time fits
// the budget; with no tone left, drops the shortest salient lines. The fitted run replaces
// runs.main.
template <class Pipeline>
int fit_budget(const Options& o, const Target& tg, const Pipeline& pipeline,
               const PrepareFn& from_image, Runs& runs) {
  const auto t0 = Clock::now();
  BudgetFit& f = runs.fit;
  f.fitted = true;
  vision::PrepareOptions q = tg.po;
  q.mode = runs.main.prep.mode;
  q.faces_given = runs.main.prep.faces;
  auto attempt = [&](double s, double min_len) -> Result<Run> {
    q.tone.scale = s;
    q.lines.min_length_m = min_len;
    ++f.tries;
    return pipeline(from_image, q);
  };
  // The time is nearly linear in the scale: secant steps towards 98.5 % of the budget, kept
  // inside the bracket [lo fits, hi does not]; done within 3 % under the budget.
  std::optional<Run> best;
  const double budget = o.time_budget_s, goal = 0.985 * budget;
  double lo = 0, hi = 1;
  double s0 = 1, t0s = runs.main.time.total_s, s = std::clamp(goal / t0s, 0.02, 0.98);
  for (int i = 0; i < 8; ++i) {
    auto r = attempt(s, tg.po.lines.min_length_m);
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
  if (!best && q.mode == vision::TraceMode::portrait) {
    // No tone fits: the salient lines alone, the shortest dropped until they fit.
    double a = tg.po.lines.min_length_m, b = 0.1;
    for (int i = 0; i < 8; ++i) {
      const double m = i == 0 ? a : 0.5 * (a + b);
      auto r = attempt(0, m);
      if (r && r->time.total_s <= o.time_budget_s) {
        best = std::move(*r);
        f.scale = 0;
        f.salient_min_mm = m * 1e3;
        b = m;
        if (i == 0) break;
      } else {
        a = m;
      }
    }
  }
  f.ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  if (!best) {
    std::fprintf(stderr,
                 "sketch-plan: %s: no plan fits --time-budget %g s (the whole tone takes %.0f s); "
                 "give a longer budget\n",
                 o.image.c_str(), o.time_budget_s, f.full_s);
    return 1;
  }
  char buf[256];
  if (f.salient_min_mm > 0)
    std::snprintf(buf, sizeof buf, "all of the tone, and the salient lines shorter than %.1f mm",
                  f.salient_min_mm);
  else
    std::snprintf(buf, sizeof buf, "%.0f %% of the tone's darkness", 100 * (1 - f.scale));
  f.dropped = buf;
  best->prep.mode_reason = runs.main.prep.mode_reason;
  best->prep.faces_note = runs.main.prep.faces_note;
  best->prep.ms = runs.main.prep.ms;  // the preparation's own times; the fit's are f.ms
  runs.main = std::move(*best);
  return 0;
}

// SVG: the page onto the region (as a picture's box), or at its actual size with its user
// origin at the region's top-left corner; flattened to the tolerance on the paper.
int read_drawing(const Options& o, Input& in, const vision::PrepareOptions& po,
                 vision::SvgDrawing& drawing, kinematics::ImageToTable& map) {
  const auto t0 = Clock::now();
  const auto& rg = po.region;
  auto map_of = [&](const vision::SvgPage& page) -> Result<kinematics::ImageToTable> {
    if (o.actual_size) {
      if (!(page.mm_per_unit > 0))
        return fail("--actual-size: the root <svg> gives no absolute width and height");
      const double k = page.mm_per_unit * 1e-3;
      return kinematics::ImageToTable{k, -k, rg.x_min_m, rg.y_max_m};
    }
    return kinematics::ImageToTable::make({page.x, page.x + page.w, page.y, page.y + page.h}, rg,
                                          po.fit, kinematics::VToTableY::decreasing);
  };
  vision::SvgOptions so;
  so.layers = o.layers;
  so.tolerance = [&](const vision::SvgPage& page) {
    const auto m = map_of(page);
    if (!m) return 0.0;
    return o.flatten_mm * 1e-3 / std::min(m->scale_x(), m->scale_y());
  };
  auto d = vision::read_svg(in.svg_text, o.image, so);
  if (!d) {
    std::fprintf(stderr, "sketch-plan: %s\n", d.error().c_str());
    return 1;
  }
  auto m = map_of(d->page);
  if (!m) {
    std::fprintf(stderr, "sketch-plan: %s: %s\n", o.image.c_str(), m.error().c_str());
    return 1;
  }
  if (o.actual_size) {
    for (const auto& l : d->lines)
      for (const auto& q : l.points) {
        const Eigen::Vector2d t = m->apply(q.x, q.y);
        if (t.x() < rg.x_min_m - 1e-9 || t.x() > rg.x_max_m + 1e-9 || t.y() < rg.y_min_m - 1e-9 ||
            t.y() > rg.y_max_m + 1e-9) {
          std::fprintf(stderr,
                       "sketch-plan: %s: at its actual size the drawing reaches (%.1f, %.1f) mm, "
                       "outside the region; drop --actual-size to fit it\n",
                       o.image.c_str(), t.x() * 1e3, t.y() * 1e3);
          return 1;
        }
      }
  }
  drawing = std::move(*d);
  map = *m;
  in.load_ms += std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  in.img.source_width = static_cast<int>(std::lround(drawing.page.w));
  in.img.source_height = static_cast<int>(std::lround(drawing.page.h));
  return 0;
}

int prepare_runs(const Options& o, Input& in, const Target& tg, Runs& runs) {
  const std::string image_name = std::filesystem::path(o.image).filename().string();
  const PrepareFn from_image = [&](const vision::PrepareOptions& x) {
    return vision::prepare(in.img.gray, x);
  };
  kinematics::ImageToTable svg_map;
  if (in.svg) {
    runs.drawing.emplace();
    if (int rc = read_drawing(o, in, tg.po, *runs.drawing, svg_map)) return rc;
  }
  const PrepareFn from_svg = [&](const vision::PrepareOptions& x) {
    return vision::prepare_lines(runs.drawing->lines, svg_map, x);
  };
  auto pipeline = [&](const PrepareFn& how, const vision::PrepareOptions& po) {
    return run_pipeline(how, po, image_name, in.img.source_width, in.img.source_height, tg.cfg(),
                        tg.g());
  };
  auto main_run = pipeline(in.svg ? from_svg : from_image, tg.po);
  if (!main_run) {
    std::fprintf(stderr, "sketch-plan: %s: %s\n", o.image.c_str(), main_run.error().c_str());
    return 1;
  }
  runs.main = std::move(*main_run);
  runs.fit.budget_s = o.time_budget_s;
  runs.fit.full_s = runs.main.time.total_s;
  if (toned(runs.main.prep.mode) && o.time_budget_s > 0 &&
      runs.main.time.total_s > o.time_budget_s) {
    if (int rc = fit_budget(o, tg, pipeline, from_image, runs)) return rc;
  }
  if (!in.svg) score(runs.main, in.img.gray, o.view, runs.main.prep.face_boxes());
  if (!o.compare) return 0;
  vision::PrepareOptions bo = tg.po;
  bo.mode = vision::TraceMode::border;
  bo.order = vision::OrderMethod::none;
  auto b = pipeline(from_image, bo);
  if (!b) {
    std::fprintf(stderr, "sketch-plan: %s: the paper's method: %s\n", o.image.c_str(),
                 b.error().c_str());
    return 1;
  }
  runs.paper = std::move(*b);
  if (runs.main.prep.mode == vision::TraceMode::ink || toned(runs.main.prep.mode)) {
    vision::PrepareOptions eo = tg.po;
    eo.mode = vision::TraceMode::centerline;
    auto c = pipeline(from_image, eo);
    if (!c) {
      std::fprintf(stderr, "sketch-plan: %s: the edge mode: %s\n", o.image.c_str(),
                   c.error().c_str());
      return 1;
    }
    runs.edges = std::move(*c);
  }
  if (toned(runs.main.prep.mode)) {
    // The reference: 4 levels on a fixed 1 mm grid.
    const kinematics::ImageToTable& map = runs.main.prep.map;
    const double m_per_px = std::sqrt(map.scale_x() * map.scale_y());
    const PrepareFn grid = [&](const vision::PrepareOptions& x) {
      return vision::prepare_lines(vision::grid_hatching(in.img.gray, m_per_px, 0.001, 4), map, x);
    };
    auto r = pipeline(grid, tg.po);
    if (!r) {
      std::fprintf(stderr, "sketch-plan: %s: the reference hatching: %s\n", o.image.c_str(),
                   r.error().c_str());
      return 1;
    }
    runs.grid = std::move(*r);
  }
  for (std::optional<Run>* x : {&runs.paper, &runs.edges, &runs.grid})
    if (*x) score(**x, in.img.gray, o.view, runs.main.prep.face_boxes());
  return 0;
}

// The plan must be drawable: the same check sketchd makes before anything moves.
int check_preflight(const Options& o, const Target& tg, const Runs& runs) {
  if (!tg.setup) return 0;
  const auto pf = motion::preflight(runs.main.plan, *runs.main.path, *tg.geometry,
                                    tg.setup->robot.loop.period_s);
  if (!pf) {
    std::fprintf(stderr, "sketch-plan: the plan fails sketchd's preflight with %s: %s\n",
                 o.config.c_str(), pf.error().c_str());
    return 1;
  }
  return 0;
}

// What a run made, for people (to_text) and for programs (to_json, the --stats file).
struct PlanReport {
  const Options& o;
  const Input& in;
  const Target& tg;
  const Runs& runs;

  [[nodiscard]] double home_travel_m(const Run& x) const {
    return x.plan.strokes.empty()
               ? 0.0
               : std::hypot(x.plan.strokes.front().points_m.front()[0] - x.prep.home_m.x,
                            x.plan.strokes.front().points_m.front()[1] - x.prep.home_m.y);
  }
  [[nodiscard]] bool auto_canny() const { return o.prep.edges.high <= 0; }
  [[nodiscard]] std::string to_json() const;
  [[nodiscard]] std::string to_text() const;
};

std::string PlanReport::to_json() const {
  const Run& r = runs.main;
  const vision::Prepared& p = r.prep;
  const vision::TimeEstimate& e = r.time;
  const vision::PrepareOptions& po = tg.po;
  JsonWriter j;
  j.begin_object();
  j.key("image").begin_object().field("path", o.image).field("width_px", in.img.source_width);
  j.field("height_px", in.img.source_height).field("used_width_px", in.img.gray.cols);
  j.field("used_height_px", in.img.gray.rows).end_object();
  j.newline().key("config");
  if (o.config.empty()) {
    j.null();
  } else {
    j.value(o.config);
  }
  j.newline().key("options").begin_object();
  j.field("mode", vision::to_string(po.mode)).field("order", vision::to_string(po.order));
  j.field("seams", po.seams).field_fixed("blur_sigma_px", po.edges.blur_sigma_px, 3);
  j.field("canny_auto", auto_canny()).field("smooth_passes", po.smooth_passes);
  j.field_fixed("simplify_mm", po.simplify_m * 1e3, 4);
  j.field_fixed("min_length_mm", po.min_length_m * 1e3, 4);
  j.field_fixed("join_mm", po.join_radius_m * 1e3, 4);
  j.field_fixed("retrace_mm", po.retrace_m * 1e3, 4);
  j.field("fit", po.fit == kinematics::FitMode::fit ? "fit" : "stretch");
  j.key("region_mm").begin_array();
  for (double v : {po.region.x_min_m, po.region.x_max_m, po.region.y_min_m, po.region.y_max_m}) {
    j.fixed(v * 1e3, 3);
  }
  j.end_array().key("home_mm").begin_array().fixed(p.home_m.x * 1e3, 3);
  j.fixed(p.home_m.y * 1e3, 3).end_array().end_object();
  j.newline().field("mode_chosen", vision::to_string(p.mode)).field("mode_reason", p.mode_reason);
  if (runs.drawing) {
    const vision::SvgDrawing& d = *runs.drawing;
    j.newline().key("svg").begin_object().field("shapes", d.shapes).key("page").begin_array();
    for (double v : {d.page.x, d.page.y, d.page.w, d.page.h}) j.fixed(v, 4);
    j.end_array().field_fixed("mm_per_unit", d.page.mm_per_unit, 6);
    j.field_fixed("flatten_mm", o.flatten_mm, 4).field("actual_size", o.actual_size);
    j.key("notes").begin_array();
    for (const auto& n : d.notes) j.value(n);
    j.end_array().end_object();
  }
  j.newline().key("ink");
  if (p.ink) {
    const vision::Ink& k = *p.ink;
    j.begin_object().field("threshold", k.threshold).field("paper_px", k.background_px);
    j.field_fixed("fraction", k.ink_fraction, 5).field_fixed("contrast", k.contrast, 2);
    j.field("wide_px", k.wide_px).field_fixed("wide_share", k.wide_share, 5);
    j.field_fixed("width_px", p.ink_width_px, 2).field("filled", p.filled);
    j.field_fixed("fill_mm", p.fill_length_m * 1e3, 2).end_object();
  } else {
    j.null();
  }
  j.newline().key("edges").begin_object();
  j.field("reference", p.mode == vision::TraceMode::ink   ? "ink skeleton"
                       : p.mode == vision::TraceMode::svg ? "svg lines"
                                                          : "canny edges");
  j.field_fixed("canny_low", p.edges.low, 2).field_fixed("canny_high", p.edges.high, 2);
  j.field("pixels", p.edges.pixels).field("skeleton_pixels", p.trace.skeleton_pixels);
  j.field("isolated_pixels", p.trace.isolated_pixels);
  j.field_fixed("length_mm", p.edge_length_m * 1e3, 3).key("coverage");
  if (runs.drawing) {
    j.null();
  } else {
    j.value(r.coverage);
  }
  j.end_object();
  j.newline().field("strokes", e.strokes).field("closed_strokes", r.closed);
  j.field("points", r.points).field("traced", p.traced).field("merged", p.merged);
  j.field("dropped", p.dropped).field("joined", p.order.joins);
  j.newline().field_fixed("pen_down_mm", e.pen_down_m * 1e3, 3);
  j.field_fixed("retraced_mm", r.retraced_m * 1e3, 3);
  j.field_fixed("pen_up_mm", e.pen_up_m * 1e3, 3);
  j.field_fixed("home_travel_mm", home_travel_m(r) * 1e3, 3);
  j.field("pen_lifts", e.pen_lifts).field("bridged", p.bridged);
  j.newline().key("order").begin_object();
  j.field_fixed("travel_given_mm", p.order.travel_given * 1e3, 3);
  j.field_fixed("travel_greedy_mm", p.order.travel_greedy * 1e3, 3);
  j.field_fixed("travel_final_mm", p.order.travel_final * 1e3, 3);
  j.field("two_opt_evaluations", p.order.evaluations).field("two_opt_passes", p.order.passes);
  j.field("budget_spent", p.order.budget_spent).end_object();
  j.newline().key("estimate_s").begin_object().field_fixed("total", e.total_s, 3);
  j.field_fixed("draw", e.draw_s, 3).field_fixed("travel", e.travel_s, 3);
  j.field_fixed("lift", e.lift_s, 3);
  j.field_fixed("mean_draw_speed_mm_s", e.mean_draw_speed_m_s * 1e3, 3);
  j.field("joint_limits", e.joint_limits).end_object();
  j.newline().key("prep_ms").begin_object().field_fixed("load", in.load_ms, 4);
  j.field_fixed("edges", p.ms.edges_ms, 4).field_fixed("trace", p.ms.trace_ms, 4);
  j.field_fixed("map", p.ms.map_ms, 4).field_fixed("cleanup", p.ms.cleanup_ms, 4);
  j.field_fixed("order", p.ms.order_ms, 4).field_fixed("faces", p.ms.faces_ms, 4);
  j.field_fixed("total", in.load_ms + p.ms.total_ms(), 4).end_object();
  j.newline().key("faces");
  if (p.faces_searched || !p.faces_note.empty()) {
    j.begin_object().field("searched", p.faces_searched).field("note", p.faces_note);
    j.field_fixed("ms", p.ms.faces_ms, 3).key("found").begin_array();
    for (const auto& f : p.faces) {
      j.begin_object().field("kind", f.kind).key("box_px").begin_array();
      j.value(f.box.x).value(f.box.y).value(f.box.width).value(f.box.height).end_array();
      j.end_object();
    }
    j.end_array().end_object();
  } else {
    j.null();
  }
  j.newline().key("hatching");
  if (p.mode == vision::TraceMode::tone || p.mode == vision::TraceMode::portrait) {
    j.begin_object().field_fixed("pen_width_mm", po.tone.pen_width_m * 1e3, 3);
    j.field_fixed("layer_cover", po.tone.layer_cover, 3);
    j.field_fixed("pitch_mm", p.tone.pitch_m * 1e3, 3).field("layers", po.tone.layers);
    j.field_fixed("face_highlights", p.faces.empty() ? 0.0 : po.tone.face_highlights, 2);
    j.field("layers_drawn", p.tone.layers_drawn).key("thresholds").begin_array();
    for (double v : p.tone.thresholds) j.fixed(v, 4);
    j.end_array().field("lines", p.tone.lines).field("links", p.tone.links);
    j.field_fixed("hatch_mm", p.hatch_length_m * 1e3, 2);
    j.field("salient_lines", p.salient_lines);
    j.field_fixed("salient_mm", p.salient_length_m * 1e3, 2).end_object();
  } else {
    j.null();
  }
  const BudgetFit& f = runs.fit;
  j.newline().key("budget").begin_object().field_fixed("budget_s", f.budget_s, 1);
  j.field("fits", f.budget_s <= 0 || e.total_s <= f.budget_s);
  j.field_fixed("whole_s", f.full_s, 3).field("fitted", f.fitted);
  j.field_fixed("tone_scale", f.scale, 4);
  j.field_fixed("salient_min_mm", f.salient_min_mm, 3).field("tries", f.tries);
  j.field_fixed("ms", f.ms, 2).field("dropped", f.dropped.empty() ? "nothing" : f.dropped);
  j.end_object();
  auto tone_json = [&](const Run& x) {
    if (!x.tone) {
      j.null();
      return;
    }
    auto score = [&](const vision::ToneScore& t) {
      j.begin_object().field_fixed("ssim", t.ssim, 4).field_fixed("corr", t.corr, 4);
      j.field_fixed("picture_dark", t.picture_dark, 4);
      j.field_fixed("drawing_dark", t.drawing_dark, 4).end_object();
    };
    j.begin_object().field_fixed("ssim", x.tone->whole.ssim, 4);
    j.field_fixed("corr", x.tone->whole.corr, 4);
    j.field_fixed("picture_dark", x.tone->whole.picture_dark, 4);
    j.field_fixed("drawing_dark", x.tone->whole.drawing_dark, 4);
    j.field_fixed("view_blur_mm", o.view.blur_m * 1e3, 3);
    j.field_fixed("pen_width_mm", o.view.pen_width_m * 1e3, 3);
    j.field_fixed("ms", x.check_ms, 2).key("faces").begin_array();
    for (const auto& b : x.tone->boxes) score(b);
    j.end_array().end_object();
  };
  j.newline().key("tone");
  tone_json(r);
  if (runs.grid) {
    const vision::TimeEstimate& c = runs.grid->time;
    j.newline().key("grid_hatching").begin_object().field("levels", 4);
    j.field_fixed("pitch_mm", 1.0, 1).field("strokes", c.strokes);
    j.field_fixed("pen_down_mm", c.pen_down_m * 1e3, 3).field_fixed("estimate_s", c.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / c.total_s, 4).key("tone");
    tone_json(*runs.grid);
    j.end_object();
  }
  if (runs.paper) {
    const vision::TimeEstimate& b = runs.paper->time;
    j.newline().key("paper_method").begin_object().field("strokes", b.strokes);
    j.field_fixed("pen_down_mm", b.pen_down_m * 1e3, 3);
    j.field_fixed("pen_up_mm", b.pen_up_m * 1e3, 3).field_fixed("estimate_s", b.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / b.total_s, 4);
    j.field_fixed("pen_down_ratio", e.pen_down_m / b.pen_down_m, 4).end_object();
  }
  if (runs.edges) {
    const vision::TimeEstimate& c = runs.edges->time;
    j.newline().key("edge_mode").begin_object().field("strokes", c.strokes);
    j.field_fixed("pen_down_mm", c.pen_down_m * 1e3, 3).field_fixed("estimate_s", c.total_s, 3);
    j.field_fixed("time_ratio", e.total_s / c.total_s, 4);
    j.field_fixed("pen_down_ratio", e.pen_down_m / c.pen_down_m, 4).key("tone");
    tone_json(*runs.edges);
    j.end_object();
  }
  j.end_object();
  return j.str() + "\n";
}

std::string PlanReport::to_text() const {
  const Run& r = runs.main;
  const vision::Prepared& p = r.prep;
  const vision::TimeEstimate& e = r.time;
  const vision::PrepareOptions& po = tg.po;
  const vision::SvgDrawing* drawing = runs.drawing ? &*runs.drawing : nullptr;
  std::string t;
  if (drawing)
    tools::appendf(t, "sketch-plan: %s (SVG), order %s\n", o.image.c_str(),
                   vision::to_string(po.order));
  else
    tools::appendf(t, "sketch-plan: %s (%dx%d px, used %dx%d), %s, order %s\n", o.image.c_str(),
                   in.img.source_width, in.img.source_height, in.img.gray.cols, in.img.gray.rows,
                   vision::to_string(p.mode), vision::to_string(po.order));
  tools::appendf(t, "  region      %.1f x %.1f mm at (%.1f, %.1f) mm; home (%.1f, %.1f) mm\n",
                 (po.region.x_max_m - po.region.x_min_m) * 1e3,
                 (po.region.y_max_m - po.region.y_min_m) * 1e3, po.region.x_min_m * 1e3,
                 po.region.y_min_m * 1e3, p.home_m.x * 1e3, p.home_m.y * 1e3);
  if (po.mode == vision::TraceMode::automatic && !drawing)
    tools::appendf(t, "  mode        %s, chosen: %s\n", vision::to_string(p.mode),
                   p.mode_reason.c_str());
  if (drawing) {
    tools::appendf(
        t, "  svg         %d shapes on a %.4g x %.4g page, %s; curves flattened to %.3g mm\n",
        drawing->shapes, drawing->page.w, drawing->page.h,
        o.actual_size ? "at its actual size" : "fitted to the region", o.flatten_mm);
    for (const auto& n : drawing->notes) tools::appendf(t, "  note        %s\n", n.c_str());
  } else if (p.mode == vision::TraceMode::ink)
    tools::appendf(t,
                   "  ink         threshold %d (%s) after the paper's shading (%d px disc); "
                   "%.1f %% of the picture, lines %.1f px wide; %d skeleton px, %.2f %% within "
                   "1 px of a stroke%s\n",
                   p.ink->threshold, po.ink.threshold < 0 ? "Otsu" : "given", p.ink->background_px,
                   100 * p.ink->ink_fraction, p.ink_width_px, p.edges.pixels, 100 * r.coverage,
                   p.filled ? "; wide ink filled" : "");
  else
    tools::appendf(
        t, "  edges       Canny %.0f/%.0f (%s), %d edge px, %.2f %% within 1 px of a stroke\n",
        p.edges.low, p.edges.high, auto_canny() ? "automatic" : "given", p.edges.pixels,
        100 * r.coverage);
  tools::appendf(
      t,
      "  strokes     %d (%d closed, %d points; traced %d, gaps bridged %d, merged %d, dropped %d, "
      "joined %d)\n",
      e.strokes, r.closed, r.points, p.traced, p.bridged, p.merged, p.dropped, p.order.joins);
  tools::appendf(
      t,
      "  pen down    %.1f mm (%.2fx the line length %.1f mm; %.1f mm of it retraced); pen up "
      "%.1f mm between strokes + %.1f mm from home\n",
      e.pen_down_m * 1e3, p.edge_length_m > 0 ? e.pen_down_m / p.edge_length_m : 0.0,
      p.edge_length_m * 1e3, r.retraced_m * 1e3, e.pen_up_m * 1e3, home_travel_m(r) * 1e3);
  tools::appendf(t, "  travel      as traced %.1f mm, greedy %.1f mm, final %.1f mm (from home)\n",
                 p.order.travel_given * 1e3, p.order.travel_greedy * 1e3,
                 p.order.travel_final * 1e3);
  tools::appendf(t, "  pen lifts   %d\n", e.pen_lifts);
  tools::appendf(
      t,
      "  est. time   %.1f s: draw %.1f s (mean %.1f mm/s), travel %.1f s, lift/lower %.1f s "
      "[%s]\n",
      e.total_s, e.draw_s, e.mean_draw_speed_m_s * 1e3, e.travel_s, e.lift_s,
      tg.setup ? "config limits, joint speeds applied" : "default limits, table frame only");
  tools::appendf(
      t,
      "  prep time   %.2f ms: load %.2f, edges %.2f, trace %.2f, map %.2f, clean-up %.2f, "
      "order %.2f\n",
      in.load_ms + p.ms.total_ms(), in.load_ms, p.ms.edges_ms, p.ms.trace_ms, p.ms.map_ms,
      p.ms.cleanup_ms, p.ms.order_ms);
  if (runs.paper) {
    const vision::TimeEstimate& b = runs.paper->time;
    tools::appendf(t,
                   "  paper       border following, order as found: %d strokes, %.1f mm down, "
                   "%.1f mm up, %.1f s; this plan takes %.2fx the time, %.2fx the pen-down "
                   "length\n",
                   b.strokes, b.pen_down_m * 1e3, b.pen_up_m * 1e3, b.total_s,
                   e.total_s / b.total_s, e.pen_down_m / b.pen_down_m);
  }
  if (runs.edges) {
    const vision::TimeEstimate& c = runs.edges->time;
    tools::appendf(t,
                   "  edge mode   each Canny edge once: %d strokes, %.1f mm down, %.1f s; this "
                   "plan takes %.2fx the time, %.2fx the pen-down length\n",
                   c.strokes, c.pen_down_m * 1e3, c.total_s, e.total_s / c.total_s,
                   e.pen_down_m / c.pen_down_m);
  }
  if (p.faces_searched || !p.faces_note.empty()) {
    tools::appendf(t, "  faces       %zu found (%s)", p.faces.size(), p.faces_note.c_str());
    for (const auto& f : p.faces)
      tools::appendf(t, "; %s %dx%d px at (%d, %d)", f.kind.c_str(), f.box.width, f.box.height,
                     f.box.x, f.box.y);
    t += "\n";
  }
  if (p.mode == vision::TraceMode::tone || p.mode == vision::TraceMode::portrait) {
    tools::appendf(t,
                   "  tone        %d of %d layers at %.2f mm pitch (pen %.2f mm), %d hatch lines "
                   "linked %d times, %.0f mm; salient lines %d, %.0f mm\n",
                   p.tone.layers_drawn, po.tone.layers, p.tone.pitch_m * 1e3,
                   po.tone.pen_width_m * 1e3, p.tone.lines, p.tone.links, p.hatch_length_m * 1e3,
                   p.salient_lines, p.salient_length_m * 1e3);
  }
  if (runs.fit.budget_s > 0) {
    const BudgetFit& f = runs.fit;
    if (f.fitted)
      tools::appendf(t,
                     "  budget      %.0f s: the whole tone takes %.0f s; dropped %s to fit "
                     "(%d tries, %.0f ms)\n",
                     f.budget_s, f.full_s, f.dropped.c_str(), f.tries, f.ms);
    else
      tools::appendf(t, "  budget      %.0f s: %s\n", f.budget_s,
                     e.total_s <= f.budget_s ? "fits, nothing dropped"
                                             : "over it (only tone and portrait modes fit it)");
  }
  auto tone_line = [&](const char* what, const Run& x) {
    if (!x.tone) return;
    tools::appendf(t, "  %-11s blurred %.1f mm: SSIM %.3f, corr %.3f; dark %.2f (picture %.2f)",
                   what, o.view.blur_m * 1e3, x.tone->whole.ssim, x.tone->whole.corr,
                   x.tone->whole.drawing_dark, x.tone->whole.picture_dark);
    for (const auto& b : x.tone->boxes)
      tools::appendf(t, "; face SSIM %.3f, corr %.3f", b.ssim, b.corr);
    tools::appendf(t, "; %.0f s\n", x.time.total_s);
  };
  tone_line("tone check", r);
  if (runs.edges) tone_line("edge mode", *runs.edges);
  if (runs.grid) tone_line("grid hatch", *runs.grid);
  t += "  wrote       " + o.output;
  if (!o.svg.empty()) t += ", " + o.svg;
  if (!o.stats.empty()) t += ", " + o.stats;
  t += "\n";
  return t;
}

// Everything is computed; now the files, all or none.
int write_outputs(const Options& o, const Input& in, const Target& tg, const Runs& runs,
                  const PlanReport& rep) {
  const motion::Plan& plan = runs.main.plan;
  std::vector<std::pair<std::string, std::string>> files;
  files.emplace_back(o.output, "# prepared by sketch-plan from " + plan.source.image + " (" +
                                   vision::to_string(runs.main.prep.mode) + ", order " +
                                   vision::to_string(tg.po.order) + ")\n" +
                                   motion::plan_to_yaml(plan));
  if (!o.svg.empty()) {
    files.emplace_back(o.svg, vision::plan_svg(plan, tg.po.region, runs.main.prep.home_m,
                                               "sketch-plan: " + plan.source.image));
  }
  if (!o.stats.empty()) files.emplace_back(o.stats, rep.to_json());
  if (!o.preview.empty()) {
    if (runs.drawing) {
      std::fprintf(stderr, "sketch-plan: --preview draws a picture beside its plan, not SVG\n");
      return 2;
    }
    std::string png = vision::preview_png(in.img.gray, runs.main.prep.strokes, runs.main.prep.map,
                                          o.view.pen_width_m);
    if (png.empty()) {
      std::fprintf(stderr, "sketch-plan: %s: the preview could not be encoded\n",
                   o.preview.c_str());
      return 1;
    }
    files.emplace_back(o.preview, std::move(png));
  }
  if (const Result<> w = tools::write_files_atomically(files); !w) {
    std::fprintf(stderr, "sketch-plan: %s\n", w.error().c_str());
    return 1;
  }
  return 0;
}

int run(const Options& o) {
  Input in;
  if (int rc = load_input(o, in)) return rc;
  Target tg;
  if (int rc = map_to_table(o, tg)) return rc;
  Runs runs;
  if (int rc = prepare_runs(o, in, tg, runs)) return rc;
  if (int rc = check_preflight(o, tg, runs)) return rc;
  const PlanReport report{o, in, tg, runs};
  if (int rc = write_outputs(o, in, tg, runs, report)) return rc;
  if (!o.quiet) std::fputs(report.to_text().c_str(), stdout);
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  // A small tool should start like one (docs/sketch-plan.md, "Start-up"). One thread: a 300 px
  // picture takes a few ms, less than starting OpenCV's thread pool. Freed images stay in the
  // heap for the next stage instead of going back to the kernel and faulting in again.
  cv::setNumThreads(0);
  mallopt(M_MMAP_THRESHOLD, 64 << 20);
  mallopt(M_TRIM_THRESHOLD, 128 << 20);
  std::vector<std::string_view> args(argv + 1, argv + argc);
  bool help = false;
  auto o = parse_args(args, help);
  if (help) {
    std::fputs(kUsage, stdout);
    return 0;
  }
  if (!o) {
    std::fprintf(stderr, "sketch-plan: %s\n", o.error().c_str());
    return 2;
  }
  return run(*o);
}
