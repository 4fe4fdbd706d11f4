// sketch-calibrate teach: the table→robot calibration taught by hand (sketch_calibrate_teach.cpp).
#pragma once

#include <span>
#include <string_view>

namespace sketchbot::tools {

/// Runs `sketch-calibrate teach` with the arguments after "teach"; returns the exit code.
int run_teach(std::span<const std::string_view> args);

}  // namespace sketchbot::tools
