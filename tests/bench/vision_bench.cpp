// Stroke preparation per stage, on the bundled example images scaled to 300 px (the paper's
// size): decoding, edges (blur + Canny) or ink (flatten, threshold, rule), tracing, clean-up
// (simplify, drop), routing (gap bridging and the postman merge), ordering, and the whole
// pipeline after decoding (automatic mode, as sketch-plan runs it). The reference in the same run
// is the paper's own pipeline (blur, Canny, findContours). Then tone and portraits, with the
// reference hatching on a fixed grid. Figures: docs/sketch-plan.md.
#include <benchmark/benchmark.h>

#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "sketchbot/vision/cleanup.hpp"
#include "sketchbot/vision/faces.hpp"
#include "sketchbot/vision/features.hpp"
#include "sketchbot/vision/image_io.hpp"
#include "sketchbot/vision/ink.hpp"
#include "sketchbot/vision/prepare.hpp"
#include "sketchbot/vision/tone.hpp"
#include "sketchbot/vision/tone_check.hpp"

namespace {

using namespace sketchbot::vision;

const std::vector<std::string> kImages = {"house.png", "text.png", "chelsea.jpg", "astronaut.jpg",
                                          "horse.png"};

std::string path_of(std::int64_t i) {
  return std::string(SKETCHBOT_SOURCE_DIR) + "/examples/images/" +
         kImages[static_cast<std::size_t>(i)];
}

const cv::Mat& image(std::int64_t i) {
  static std::vector<cv::Mat> cache = [] {
    std::vector<cv::Mat> v;
    for (std::size_t k = 0; k < kImages.size(); ++k) {
      auto img = load_grayscale(path_of(static_cast<std::int64_t>(k)), 300);
      if (!img.ok()) std::abort();
      v.push_back(img->gray);
    }
    return v;
  }();
  return cache[static_cast<std::size_t>(i)];
}

void label(benchmark::State& st) {
  st.SetLabel(kImages[static_cast<std::size_t>(st.range(0))]);
}

void BM_Load(benchmark::State& st) {
  const std::string p = path_of(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(load_grayscale(p, 300));
  label(st);
}

// The reference for decoding, in the same run: what the loader did before issue 16, OpenCV's
// imdecode (libpng and libjpeg-turbo inside it too), then the same gray conversion and resize.
void BM_LoadImdecode(benchmark::State& st) {
  std::ifstream in(path_of(st.range(0)), std::ios::binary);
  const std::vector<unsigned char> bytes((std::istreambuf_iterator<char>(in)),
                                         std::istreambuf_iterator<char>());
  for (auto _ : st) {
    cv::Mat raw = cv::imdecode(bytes, cv::IMREAD_UNCHANGED), gray, out;
    if (raw.channels() == 3)
      cv::cvtColor(raw, gray, cv::COLOR_BGR2GRAY);
    else
      gray = raw;
    const double s = 300.0 / std::max(gray.cols, gray.rows);
    cv::resize(gray, out, cv::Size(), s, s, cv::INTER_AREA);
    benchmark::DoNotOptimize(out.data);
  }
  label(st);
}

void BM_Edges(benchmark::State& st) {
  const cv::Mat& g = image(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(detect_edges(g, {}));
  label(st);
}

void BM_TraceCenterline(benchmark::State& st) {
  const Edges e = detect_edges(image(st.range(0)), {});
  for (auto _ : st) {
    Polylines l = trace_centerline(e.mask);
    smooth(l, 2);
    benchmark::DoNotOptimize(l);
  }
  label(st);
}

void BM_Ink(benchmark::State& st) {
  const cv::Mat& g = image(st.range(0));
  for (auto _ : st) {
    const Ink ink = find_ink(g, {});
    benchmark::DoNotOptimize(looks_like_line_art(ink, nullptr));
  }
  label(st);
}

// The traced lines of the mode automatic picks, mapped to the paper's 15 cm and simplified.
Polylines traced_mapped(std::int64_t i) {
  PrepareOptions o;
  o.order = OrderMethod::none;
  o.retrace_m = 0;
  o.join_radius_m = 0;
  o.min_length_m = 0;
  const Prepared p = *prepare(image(i), o);
  const bool ink = p.mode == TraceMode::ink;
  Polylines traced =
      ink ? trace_centerline(p.ink->mask, nullptr, 2) : trace_centerline(p.edges.mask);
  smooth(traced, 2);
  const double s = 0.15 / 300;
  for (auto& l : traced)
    for (auto& q : l.points) q *= s;
  simplify(traced, o.simplify_m);
  return traced;
}

void BM_Cleanup(benchmark::State& st) {
  const Polylines traced = traced_mapped(st.range(0));
  const PrepareOptions o;
  for (auto _ : st) {
    Polylines l = traced;
    simplify(l, o.simplify_m);
    drop_short(l, o.min_length_m);
    benchmark::DoNotOptimize(l);
  }
  label(st);
}

void BM_Routing(benchmark::State& st) {
  const Polylines traced = traced_mapped(st.range(0));
  const PrepareOptions o;
  for (auto _ : st) {
    Polylines l = traced;
    bridge_gaps(l, o.join_radius_m);
    benchmark::DoNotOptimize(merge_near_ends(l, o.join_radius_m, o.retrace_m));
  }
  label(st);
}

void BM_Order(benchmark::State& st) {
  PrepareOptions o;
  o.order = OrderMethod::none;
  const Polylines given = prepare(image(st.range(0)), o)->strokes;
  for (auto _ : st) {
    Polylines l = given;
    OrderOptions oo;
    oo.join_radius = o.join_radius_m;
    benchmark::DoNotOptimize(order_strokes(l, oo));
  }
  label(st);
}

void BM_Prepare(benchmark::State& st) {
  const cv::Mat& g = image(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(prepare(g, {}));
  label(st);
}

// The reference: what the paper does (blur, Canny, Suzuki–Abe), nothing else.
void BM_PaperPipeline(benchmark::State& st) {
  const cv::Mat& g = image(st.range(0));
  for (auto _ : st) {
    const Edges e = detect_edges(g, {});
    benchmark::DoNotOptimize(trace_border(e.mask));
  }
  label(st);
}

// ---- Tone and portraits (issue 22), on the photos with faces and the camera man, drawn on the
// loopback table's 120 x 80 mm, single-threaded as sketch-plan runs (cv::setNumThreads(0)).

const std::vector<std::string> kPhotos = {"astronaut.jpg", "hopper.jpg", "camera.jpg"};

const cv::Mat& photo(std::int64_t i) {
  static std::vector<cv::Mat> cache = [] {
    std::vector<cv::Mat> v;
    for (const std::string& n : kPhotos) {
      auto img = load_grayscale(std::string(SKETCHBOT_SOURCE_DIR) + "/examples/images/" + n, 300);
      if (!img.ok()) std::abort();
      v.push_back(img->gray);
    }
    return v;
  }();
  return cache[static_cast<std::size_t>(i)];
}

struct OneThread {
  int was = cv::getNumThreads();
  OneThread() { cv::setNumThreads(0); }
  ~OneThread() { cv::setNumThreads(was); }
  OneThread(const OneThread&) = delete;
  OneThread& operator=(const OneThread&) = delete;
};

PrepareOptions portrait_options() {
  PrepareOptions o;
  o.mode = TraceMode::portrait;
  o.region = {0, 0.12, 0, 0.08};
  return o;
}

double m_per_px(const cv::Mat& g) {
  return std::min(0.12 / g.cols, 0.08 / g.rows);
}

void photo_label(benchmark::State& st) {
  st.SetLabel(kPhotos[static_cast<std::size_t>(st.range(0))]);
}

void BM_Faces(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(detect_faces(g));
  photo_label(st);
}

// The hair's lines of every face found (hair_lines: rays over the head), on the 300 px photo.
void BM_Hair(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  const auto found = detect_faces(g);
  if (!found) std::abort();
  for (auto _ : st)
    for (const Face& f : found->faces) benchmark::DoNotOptimize(hair_lines(g, f));
  photo_label(st);
}

void BM_Flow(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  for (auto _ : st) benchmark::DoNotOptimize(tangent_flow(g, 0.005 / m_per_px(g)));
  photo_label(st);
}

void BM_Hatch(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  const cv::Mat flow = tangent_flow(g, 0.005 / m_per_px(g));
  for (auto _ : st) benchmark::DoNotOptimize(hatch_tone(g, m_per_px(g), {}, nullptr, flow));
  photo_label(st);
}

// The whole preparation of a portrait (faces, flow, salient lines, hatching, routing, order):
// the "≤ 100 ms for a 300 px image". One try of the budget; sketch-plan adds a try
// per secant step when the whole tone is over the budget.
void BM_PreparePortrait(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  const PrepareOptions o = portrait_options();
  for (auto _ : st) benchmark::DoNotOptimize(prepare(g, o));
  photo_label(st);
}

// The reference in the same run: the 4-level hatching on a 1 mm grid, routed and ordered the
// same way.
void BM_PrepareGridHatching(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  const PrepareOptions o = portrait_options();
  const auto map = sketchbot::kinematics::ImageToTable::make(
      {0, static_cast<double>(g.cols), 0, static_cast<double>(g.rows)}, o.region,
      sketchbot::kinematics::FitMode::fit, sketchbot::kinematics::VToTableY::decreasing);
  for (auto _ : st)
    benchmark::DoNotOptimize(prepare_lines(grid_hatching(g, m_per_px(g), 0.001, 4), *map, o));
  photo_label(st);
}

void BM_ToneCheck(benchmark::State& st) {
  const OneThread one;
  const cv::Mat& g = photo(st.range(0));
  const auto p = prepare(g, portrait_options());
  if (!p) std::abort();
  for (auto _ : st)
    benchmark::DoNotOptimize(tone_check(g, p->strokes, p->map, p->face_boxes(), {}));
  photo_label(st);
}

#define PHOTOS DenseRange(0, static_cast<int>(kPhotos.size()) - 1)->Unit(benchmark::kMillisecond)
BENCHMARK(BM_Faces)->PHOTOS;
BENCHMARK(BM_Hair)->PHOTOS;
BENCHMARK(BM_Flow)->PHOTOS;
BENCHMARK(BM_Hatch)->PHOTOS;
BENCHMARK(BM_PreparePortrait)->PHOTOS;
BENCHMARK(BM_PrepareGridHatching)->PHOTOS;
BENCHMARK(BM_ToneCheck)->PHOTOS;

#define IMAGES DenseRange(0, static_cast<int>(kImages.size()) - 1)->Unit(benchmark::kMicrosecond)
BENCHMARK(BM_Load)->IMAGES;
BENCHMARK(BM_LoadImdecode)->IMAGES;
BENCHMARK(BM_Edges)->IMAGES;
BENCHMARK(BM_TraceCenterline)->IMAGES;
BENCHMARK(BM_Ink)->IMAGES;
BENCHMARK(BM_Cleanup)->IMAGES;
BENCHMARK(BM_Routing)->IMAGES;
BENCHMARK(BM_Order)->IMAGES;
BENCHMARK(BM_Prepare)->IMAGES;
BENCHMARK(BM_PaperPipeline)->IMAGES;

}  // namespace

BENCHMARK_MAIN();
