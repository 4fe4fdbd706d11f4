// libFuzzer target: the execution-log reader (sketch-render's), against a fixed plan.
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sketchbot/motion/plan.hpp"
#include "sketchbot/vision/run_report.hpp"

namespace {
const sketchbot::motion::Plan& plan() {
  static const sketchbot::motion::Plan p = [] {
    sketchbot::config::Diagnostics d("plan.yaml");
    auto pl = sketchbot::motion::parse_plan(
        "version: 1\nunits: m\nframe: table\nstrokes:\n"
        "  - points: [[0.02, 0.02], [0.05, 0.02], [0.05, 0.05]]\n"
        "  - points: [[0.06, 0.06], [0.07, 0.07]]\n",
        d);
    if (!pl) __builtin_trap();
    return *pl;
  }();
  return p;
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sketchbot::config::Diagnostics diag("fuzz-log.csv");
  const auto run = sketchbot::vision::parse_run_log(
      std::string_view(reinterpret_cast<const char*>(data), size), "fuzz-log.csv", plan(), diag);
  if (run.has_value() == !diag.ok()) __builtin_trap();
  return 0;
}
