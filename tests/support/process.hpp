// Runs a program of ours as a separate process and captures what it printed.
#pragma once

#include <string>
#include <vector>

namespace sketchbot::test {

struct ProcessResult {
  int exit_code = -1;  ///< -1 when it did not exit normally
  std::string out;     ///< stdout
  std::string err;     ///< stderr
};

/// Runs `program` (a path) with `args`, feeding it `stdin_text`; waits for it.
ProcessResult run_process(const std::string& program, const std::vector<std::string>& args,
                          const std::string& stdin_text = "");

/// Path of one of our built programs (in the build's bin/).
std::string bin(const std::string& name);
/// Path under the source tree.
std::string source(const std::string& rel);
/// Reads a whole file; empty string if it cannot.
std::string read_file(const std::string& path);
/// The command that runs one of our programs: the program itself, or in a cross build the
/// target's emulator and then the program (SKETCHBOT_TEST_EMULATOR).
std::vector<std::string> target_command(const std::string& program);
/// A fresh empty directory for one test.
std::string temp_dir(const std::string& tag);

}  // namespace sketchbot::test
