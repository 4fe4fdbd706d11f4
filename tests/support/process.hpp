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

/// A program in the background (one of ours through the target's emulator in a cross build),
/// its stdout and stderr to files ("": /dev/null). The destructor waits for it.
class Background {
 public:
  Background(const std::string& program, const std::vector<std::string>& args,
             const std::string& out_path = "", const std::string& err_path = "");
  ~Background();
  Background(const Background&) = delete;
  Background& operator=(const Background&) = delete;
  [[nodiscard]] bool started() const { return pid_ > 0 || code_ >= 0; }
  void signal(int sig) const;
  /// Whether it has ended (without waiting).
  bool exited();
  /// Its exit code, or 128 + the signal that ended it.
  int wait();

 private:
  int pid_ = -1;
  int code_ = -1;
};

/// Path of one of our built programs (in the build's bin/).
std::string bin(const std::string& name);
/// Path under the source tree.
std::string source(const std::string& rel);
/// Reads a whole file; empty string if it cannot.
std::string read_file(const std::string& path);
/// The command that runs one of our programs: the program itself, or in a cross build the
/// target's emulator and then the program (SKETCHBOT_TEST_EMULATOR).
std::vector<std::string> target_command(const std::string& program);
/// True (having said why, in the test's output) when this test cannot run under the emulator
/// the programs run under (SKETCHBOT_TEST_EMULATOR): one whose command contains `which`
/// ("qemu-i386"), or any emulator when `which` is empty. The one place tests skip for it.
bool skip_under_emulator(const std::string& which, const char* why);

/// A fresh empty directory for one test.
std::string temp_dir(const std::string& tag);

/// For a run of sketchd on the real clock, the set-up file `path` as a robot's would run it:
/// where this process is root (as CI is), a copy in `dir` whose loop.priority is 50
/// (SCHED_FIFO) and whose loop.lock_memory is true outside the sanitizers (whose shadow memory
/// cannot be locked) and an emulator (qemu-user's own mappings), so other work on the machine
/// does not starve the loop. Elsewhere `path` itself, and the test says once that it runs at
/// normal priority.
std::string realtime_setup(const std::string& path, const std::string& dir);
/// For a simulator on the real clock (sketch-lola-sim, sketch-sim), the options that run it as
/// the robot's own side runs, under the same conditions: `--priority 60` (above sketchd's 50,
/// as LoLA and the drives are above their client) and `--lock-memory` where memory is locked;
/// elsewhere none.
std::vector<std::string> realtime_sim_args();
/// Whether realtime_setup() and realtime_sim_args() raise the priority here: where this
/// process is root (else it says once that the real-clock runs are at normal priority).
bool realtime_here();

/// For a real-clock test in this process (a backend against its simulated server's thread):
/// the calling thread at SCHED_FIFO `priority` while the object lives, where realtime_here();
/// threads it starts meanwhile inherit the priority. The previous scheduling comes back after.
class FifoScope {
 public:
  explicit FifoScope(int priority);
  ~FifoScope();
  FifoScope(const FifoScope&) = delete;
  FifoScope& operator=(const FifoScope&) = delete;

 private:
  int old_policy_ = -1;
  int old_priority_ = 0;
};

}  // namespace sketchbot::test
