// sketch-plan's command line (tools/sketch_plan.cpp): its flags, declared once in one table
// (the parser and --help come from it), and what they cannot say one by one.
#pragma once

#include <array>
#include <optional>
#include <string>

#include "common/flags.hpp"
#include "sketchbot/vision/plan_job.hpp"

namespace sketchbot::tools {

struct Cli {
  vision::PlanRequest req;
  vision::PlanOutputs out;
  std::string config;
  bool quiet = false;
  std::optional<std::array<double, 2>> canny;
};

/// Every flag of sketch-plan, in --help's sections: output, input, strokes, tone and faces.
void declare_sketch_plan_flags(Flags& f, Cli& c);

/// What the flags cannot say one by one; settles the request (vision::settle_request).
Result<> check_cli(Cli& c);

}  // namespace sketchbot::tools
