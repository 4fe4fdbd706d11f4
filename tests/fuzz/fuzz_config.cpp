// libFuzzer target: the robot config loader (YAML through libyaml, then every typed check).
#include <cstddef>
#include <cstdint>
#include <string_view>

#include "sketchbot/hal/backends/setup.hpp"

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  sketchbot::config::Diagnostics diag("fuzz.yaml");
  const auto cfg = sketchbot::hal::backends::parse_setup(
      std::string_view(reinterpret_cast<const char*>(data), size), diag);
  // Exactly one of the two: a config, or at least one error that formats.
  if (cfg.has_value() == !diag.ok()) __builtin_trap();
  if (!cfg) (void)diag.format_all();
  return 0;
}
