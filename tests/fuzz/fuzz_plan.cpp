// libFuzzer target: the stroke-plan loader, then the timed path and the preflight over what it
// accepts (on the shipped loopback arm), so a plan that loads can never crash what follows.
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string_view>

#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/motion/geometry.hpp"
#include "sketchbot/motion/plan.hpp"
#include "sketchbot/motion/preflight.hpp"
#include "sketchbot/motion/timed_path.hpp"

namespace {

struct Arm {
  sketchbot::config::RobotConfig cfg;
  std::optional<sketchbot::motion::PathGeometry> geometry;
};

const Arm& arm() {
  static const Arm a = [] {
    Arm x;
    sketchbot::config::Diagnostics d(SKETCHBOT_FUZZ_CONFIG);
    auto cfg = sketchbot::hal::backends::load_setup(SKETCHBOT_FUZZ_CONFIG, d);
    if (!cfg) __builtin_trap();
    x.cfg = cfg->robot;
    auto g = sketchbot::motion::path_geometry(x.cfg);
    if (!g) __builtin_trap();
    x.geometry = *g;
    return x;
  }();
  return a;
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  using namespace sketchbot;
  config::Diagnostics diag("fuzz-plan.yaml");
  const auto plan =
      motion::parse_plan(std::string_view(reinterpret_cast<const char*>(data), size), diag);
  if (plan.has_value() == !diag.ok()) __builtin_trap();
  if (!plan) return 0;
  // Bounded work per input: the preflight samples the whole path.
  if (plan->point_count() > 2000) return 0;
  const Arm& a = arm();
  const auto path = motion::TimedPath::build(*plan, a.cfg.motion, *a.geometry);
  if (!path) return 0;
  if (path->duration_s() > 600) return 0;
  (void)motion::preflight(*plan, *path, *a.geometry, a.cfg.loop.period_s);
  return 0;
}
