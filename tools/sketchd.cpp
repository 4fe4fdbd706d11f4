// sketchd: the controller process. See tools/sketchd/sketchd_cli.hpp.
#include <cstdio>
#include <string_view>
#include <vector>

#include "sketchd/sketchd_cli.hpp"

int main(int argc, char** argv) {
  std::vector<std::string_view> args(argv + 1, argv + argc);
  auto parsed = sketchbot::tools::parse_sketchd_args(args);
  if (!parsed) {
    std::fprintf(stderr, "sketchd: %s\n", parsed.error().c_str());
    return 2;
  }
  return sketchbot::tools::run_sketchd(*parsed);
}
