// sketch-plan: offline stroke preparation. A picture or SVG → lines → ordered strokes → a stroke
// plan in the table frame, with an SVG preview and statistics. The work is vision's plan job
// (vision/plan_job.hpp); this is its command line and its files. docs/sketch-plan.md.
#include <malloc.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <string_view>
#include <vector>

#include "common/cli_support.hpp"
#include "common/flags.hpp"
#include "sketch_plan_flags.hpp"
#include "sketchbot/vision/plan_job.hpp"

namespace {

using namespace sketchbot;
using tools::Flags;

constexpr const char* kHead = R"(usage: sketch-plan IMAGE|DRAWING.svg -o PLAN.yaml [options]

Prepares a stroke plan for sketchd from a picture or an SVG drawing: its lines (the mode's),
simplified, merged, routed, ordered to cut pen-up travel, and mapped onto the drawing region of
the table. Prints statistics. docs/sketch-plan.md.

)";

int run(tools::Cli& c) {
  const bool svg = vision::is_svg_file(c.req.image);
  if (Result<> e = vision::check_request(c.req, svg, !c.out.preview.empty()); !e) {
    std::fprintf(stderr, "sketch-plan: %s\n", e.error().c_str());
    return 2;
  }
  if (!c.config.empty()) {
    auto setup = tools::load_setup_or_report(c.config);
    if (!setup) return 1;
    c.req.robot = vision::PlanRobot{c.config, setup->robot, hal::backends::start_angles(*setup)};
  }
  // Everything is computed first; then the files, all or none.
  auto res = vision::run_plan_job(c.req);
  auto files = res ? vision::plan_output_files(c.req, *res, c.out) : Error{res.error()};
  const Result<> w = files ? tools::write_files_atomically(*files) : Error{files.error()};
  if (!w) {
    std::fprintf(stderr, "sketch-plan: %s\n", w.error().c_str());
    return 1;
  }
  if (c.quiet) return 0;
  std::string wrote = "  wrote       " + c.out.plan;
  for (const std::string* o : {&c.out.svg, &c.out.stats})
    if (!o->empty()) wrote += ", " + *o;
  std::fputs((vision::plan_report_text(c.req, *res) + wrote + "\n").c_str(), stdout);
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
  tools::Cli c;
  Flags flags(kHead);
  tools::declare_sketch_plan_flags(flags, c);
  bool help = false;
  Result<> parsed = flags.parse({argv + 1, argv + argc}, help, tools::one(c.req.image, "image"));
  if (help) {
    std::fputs(flags.help().c_str(), stdout);
    return 0;
  }
  if (parsed) parsed = tools::check_cli(c);
  if (!parsed) {
    std::fprintf(stderr, "sketch-plan: %s\n", parsed.error().c_str());
    return 2;
  }
  return run(c);
}
