#include "sketch_plan_flags.hpp"

#include <cmath>

namespace sketchbot::tools {

namespace {

constexpr double kAny = INFINITY;

void declare_output(Flags& f, Cli& c) {
  vision::PlanOutputs& o = c.out;
  f.section("output");
  f.add("-o, --output", "PLAN.yaml", "the stroke plan (docs/plan-format.md)", text(o.plan));
  f.add("--svg", "FILE", "an SVG preview in millimetres (pen-down and pen-up layers)", text(o.svg));
  f.add("--preview", "FILE.png",
        "the drawing as the pen will draw it (its width, at the real size) beside the picture",
        text(o.preview));
  f.add("--stats", "FILE.json", "the statistics as JSON", text(o.stats));
  f.on("--quiet", "print nothing on success", c.quiet);
  f.section("robot set-up and region");
  f.add("--config", "C",
        "a robot config: the region is its table rectangle, the time estimate uses its motion "
        "limits and joint speeds, the pen starts where its joints start (the simulator's initial "
        "or the hold angles), and the plan must pass sketchd's preflight",
        text(c.config));
  f.add("--region", "WxH",
        "the region's size in mm (default 150x100, the paper's; with --config: centred in the "
        "table rectangle)",
        [&c](std::string_view v) -> Result<> {
          if (Result<> r = pair(c.req.region_mm, 'x', "WxH in mm (e.g. 150x100)")(v); !r) return r;
          if ((*c.req.region_mm)[0] > 0 && (*c.req.region_mm)[1] > 0) return ok();
          return fail("--region: the region has zero or negative size (" + std::string(v) + " mm)");
        });
  f.add("--origin", "X,Y", "the region's lower-left corner in mm (default 0,0; not with --config)",
        pair(c.req.origin_mm, ',', "X,Y in mm (e.g. 10,20)"));
  f.on("--stretch", "fill the region (the paper's map) instead of keeping the aspect",
       [&c] { c.req.prep.fit = kinematics::FitMode::stretch; });
  f.add("--home", "X,Y", "where the pen starts, in mm in the table frame",
        pair(c.req.home_mm, ',', "X,Y in mm (e.g. 10,20)"));
}

void declare_input(Flags& f, Cli& c) {
  vision::PrepareOptions& p = c.req.prep;
  f.section("image, ink and edges");
  f.add("--size", "PX",
        "scale the image so its longer side is PX (default 300, the paper's; 0 keeps it as it is)",
        integer(c.req.size_px, 0, 20000));
  f.add("--blur", "SIGMA", "Gaussian blur before Canny, in pixels (default 1.4; 0 = none)",
        number(p.edges.blur_sigma_px, 0, kAny, "a number >= 0"));
  f.add("--canny", "LOW,HIGH", "Canny thresholds (default: automatic, see the docs)",
        pair(c.canny, ',', "LOW,HIGH with 0 < LOW <= HIGH",
             [](const auto& lh) { return lh[0] > 0 && lh[1] >= lh[0]; }));
  f.add("--ink-threshold", "otsu|N", "ink below N on the flattened picture (default otsu)",
        word_or_integer(p.ink.threshold, "otsu", -1, 0, 255));
  f.add("--paper", "auto|PX",
        "the disc that finds the paper's shading, in px, removed before the threshold (default "
        "auto, 5 % of the longer side; 0 = none)",
        word_or_integer(p.ink.background_px, "auto", -1, 0, 255));
  f.add("--fill", "auto|on|off",
        "ink mode: fill the ink wider than two pens with lines a pen apart, and outline it "
        "(default auto: for bold line art, which auto then draws in ink mode instead of by its "
        "edges)",
        choice(p.fill_ink, {{"auto", -1}, {"on", 1}, {"off", 0}}, "auto, on or off"));
  f.section("SVG input (an .svg file, or one that starts like SVG)");
  f.add("--flatten", "MM", "curves at most this far from their polylines (default 0.1)",
        number(c.req.flatten_mm, 0.001, 5, "a number of mm in [0.001, 5]"));
  f.add("--layers", "A,B",
        "only these top-level layers, by id or inkscape:label (default: every visible one)",
        list(c.req.layers, "a comma-separated list of layer ids or labels"));
  f.on("--actual-size",
       "draw at the SVG's own size, its origin at the region's top-left corner (default: fit its "
       "page onto the region, as a picture)",
       c.req.actual_size);
}

void declare_strokes(Flags& f, Cli& c) {
  vision::PrepareOptions& p = c.req.prep;
  f.section("strokes");
  std::string help;
  std::vector<std::pair<std::string, vision::TraceMode>> words;
  for (const vision::ModeRow& m : vision::modes()) {
    if (!m.chosen_by_word) continue;
    words.emplace_back(m.word, m.mode);
    const bool dflt = m.mode == p.mode;
    help +=
        std::string(help.empty() ? "" : "; ") + m.word + (dflt ? " (default): " : ": ") + m.draws;
  }
  f.add("--mode", vision::mode_words("|", "|"), help,
        choice(p.mode, std::move(words), vision::mode_words(", ", " or ")));
  f.add("--smooth", "N", "smoothing passes over the traced pixel chains (default 2)",
        integer(p.smooth_passes, 0, 20));
  f.add("--simplify", "MM", "Douglas-Peucker tolerance (default 0.25)",
        number(p.simplify_m, 0, kAny, "a number >= 0", 1e-3));
  f.add("--min-length", "MM", "drop strokes shorter than this (default 0.5)",
        number(p.min_length_m, 0, kAny, "a number >= 0", 1e-3));
  f.add("--join", "MM", "join stroke ends this close (default 0.5; 0 = never)",
        number(p.join_radius_m, 0, kAny, "a number >= 0", 1e-3));
  f.add("--retrace", "auto|MM",
        "route each part as a postman tour: pair its odd junctions by paths up to this long, "
        "drawn twice instead of lifting the pen (default auto: what a lift costs under the time "
        "model; 0 = never)",
        [&c, set = number(p.retrace_m, 0, kAny, "a number >= 0", 1e-3)](std::string_view v) {
          c.req.retrace_auto = v == "auto";
          return c.req.retrace_auto ? ok() : set(v);
        });
  f.add("--order", "none|greedy|two-opt", "stroke order (default two-opt)",
        choice(p.order,
               {{"none", vision::OrderMethod::none},
                {"greedy", vision::OrderMethod::greedy},
                {"two-opt", vision::OrderMethod::two_opt}},
               "none, greedy or two-opt"));
  f.on("--no-seams", "enter loops only at their first point", p.seams, false);
  f.add("--two-opt-budget", "N", "2-opt move evaluations at most (default 4000000)",
        integer(p.two_opt_budget, 0, 1'000'000'000'000LL));
  f.on("--compare",
       "also prepare the paper's method (border, order as found) and report how the two compare; "
       "for a picture also the edge mode and the reference hatching (4 levels on a 1 mm grid), "
       "with their tone self-checks",
       c.req.compare);
}

void declare_tone(Flags& f, Cli& c) {
  vision::ToneOptions& t = c.req.prep.tone;
  f.section("tone and portraits");
  f.add("--time-budget", "S",
        "the estimated drawing time must fit S seconds (default 600; 0 = no limit): tone and "
        "portrait modes thin their tone (and then their shortest lines) until it does, other "
        "modes warn",
        number(c.req.time_budget_s, 0, 1e6, "a number of seconds in [0, 1000000]"));
  f.add("--pen-width-mm", "W",
        "the pen's line width (default 0.5): the hatching's pitch, the preview and the tone "
        "self-check",
        number(t.pen_width_m, 0.1, 5, "a width in [0.1, 5] mm", 1e-3));
  f.add("--tone-layers", "N", "hatch layers at most, 1-6 (default 6)",
        integer(t.layers, 1, vision::kMaxLayers));
  f.add("--hatch-pitch-mm", "P",
        "every hatch layer's pitch (default 1.2: a 0.5 mm pen covers 42 % of the paper per layer)",
        number(c.req.hatch_pitch_mm, 0.2, 20, "a pitch in [0.2, 20] mm"));
  f.add("--view-blur-mm", "MM",
        "the self-check blurs the picture and the drawing by this Gaussian before comparing "
        "them (default 1.0)",
        number(c.req.view.blur_m, 0, 20, "a blur in [0, 20] mm", 1e-3));
  f.add("--face-highlights", "SHARE",
        "portrait: the lightest SHARE of each face is left as paper, not hatched, so that its "
        "features read (default 0.7; 0 = hatched as the rest)",
        number(t.face_highlights, 0, 1, "a share in [0, 1]"));
  vision::FaceOptions& fo = c.req.prep.faces;
  f.add("--face-finder", "F",
        "how faces are found: landmarks (dlib's detector and 68-point model, libdlib-data; the "
        "default) or cascades (OpenCV's LBP cascades, opencv-data: boxes only)",
        choice(fo.finder,
               {{"landmarks", vision::FaceFinder::landmarks},
                {"cascades", vision::FaceFinder::cascades}},
               "landmarks or cascades"));
  f.add("--frame", "F",
        "a portrait's framing: auto (its sitters, one or a group, cropped to head and shoulders "
        "so that a face fills 35 % of the drawing's height, unless the crop keeps 90 % of the "
        "picture; the default), faces (cropped wherever the crop is smaller than the picture) "
        "or whole (the whole picture)",
        choice(c.req.frame.mode,
               {{"auto", vision::Framing::automatic},
                {"faces", vision::Framing::faces},
                {"whole", vision::Framing::whole}},
               "auto, faces or whole"));
  f.on("--no-features",
       "portrait: no feature lines from the landmarks (the salient lines and the tone only, as "
       "before)",
       c.req.prep.features, false);
  f.on("--no-hair", "portrait: no hairline and head outline among the feature lines",
       c.req.prep.hair, false);
  f.add("--min-eye-px", "PX",
        "landmarks: the smallest face looked for, by its eyes' distance in the picture's own "
        "pixels (default 15)",
        number(fo.min_eye_distance_px, 6, 500, "a distance in [6, 500] px"));
}

}  // namespace

void declare_sketch_plan_flags(Flags& f, Cli& c) {
  declare_output(f, c);
  declare_input(f, c);
  declare_strokes(f, c);
  declare_tone(f, c);
}

Result<> check_cli(Cli& c) {
  if (c.req.image.empty()) return fail("no image given (see --help)");
  if (c.out.plan.empty()) return fail("no output plan given: -o PLAN.yaml");
  if (!c.config.empty() && c.req.origin_mm)
    return fail("--origin and --config: with a config the region is placed in its table rectangle");
  if (Result<> o = vision::check(c.out); !o) return o;
  if (c.canny) {
    c.req.prep.edges.low = (*c.canny)[0];
    c.req.prep.edges.high = (*c.canny)[1];
  }
  return vision::settle_request(c.req);
}

}  // namespace sketchbot::tools
