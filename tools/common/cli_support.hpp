// Small helpers the command-line tools share (start-up code; may allocate).
#pragma once

#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "sketchbot/core/appendf.hpp"
#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backends/setup.hpp"

namespace sketchbot::tools {

/// The signals of a program that drives an arm (sketchd, the teach-in), installed before the
/// backend is activated: SIGINT, SIGTERM, SIGHUP (a dropped ssh link) and SIGQUIT call `stop`,
/// which must start the controlled stop; SIGTSTP (Ctrl-Z) calls `pause` when given, else it is
/// ignored, so that job control never freezes the arm holding its last command; SIGTTIN and
/// SIGTTOU (a background process at its terminal) and SIGPIPE are ignored. The handlers must
/// be async-signal-safe.
void install_arm_signals(void (*stop)(int), void (*pause)(int) = nullptr);
/// The signals install_arm_signals() makes a controlled stop, for the help texts.
inline constexpr const char* kStopSignals = "SIGINT, SIGTERM, SIGHUP or SIGQUIT";

/// A simulator's `--priority P` and `--lock-memory`: the calling thread (the one that keeps the
/// simulated robot's time) at SCHED_FIFO priority P (0: normal scheduling) with memory locked,
/// as the robot's own side runs, so that other work on the machine does not make it late.
/// Prints what took effect and what did not, prefixed with `program`; a refusal is a warning.
/// Call it before the simulator starts its other threads.
void apply_simulator_realtime(const char* program, int priority, bool lock_memory);

/// Loads a robot set-up (config/'s sections and the backend's settings); on any error prints
/// every diagnostic (`file:line:column: ...`) to stderr and returns nothing.
std::optional<hal::backends::Setup> load_setup_or_report(const std::string& path);

/// Splits on commas, trims blanks, parses each field as a decimal number; nan and inf are
/// errors unless allow_non_finite.
Result<std::vector<double>> parse_number_row(std::string_view line, bool allow_non_finite = false);

/// True when a line looks like a header: it has a letter and does not parse as numbers.
bool looks_like_header(std::string_view line);

/// `value` as a JSON string literal (quotes added; `"` and `\` escaped, control characters
/// as \u00XX).
std::string json_quote(std::string_view value);

/// One number formatted by printf's `f` ("%.2f"): for reports that build strings.
std::string fmt(const char* f, double v);

/// printf into the end of `out` (core/appendf.hpp).
using sketchbot::appendf;

/// A whole file's bytes; empty when it cannot be read.
std::string read_file(const std::string& path);

/// Writes `content` to `path` atomically: a temporary file in the same folder, flushed, then
/// renamed over the target.
Result<> write_file_atomically(const std::string& path, std::string_view content);

/// Several files as one: every file is written to its temporary first, and only when all are
/// complete are they renamed into place. On an error no temporary stays and none of the targets
/// is left half-written (a failed rename removes the targets already renamed).
Result<> write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files);

}  // namespace sketchbot::tools
