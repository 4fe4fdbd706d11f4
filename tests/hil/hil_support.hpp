// What the HIL suites share: child processes whose output is read (sketch-sim, candump,
// sketchd), set-ups, and candump logs as frame texts.
#pragma once

#include <CppUTest/TestHarness.h>
#include <fcntl.h>
#include <poll.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <memory>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "sketchbot/hal/backends/factory.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/can/candump.hpp"
#include "support/process.hpp"

namespace sketchbot::test::hil {

using hal::backends::Setup;
namespace can = hal::can;

// A child process whose stdout we read (sketch-sim, candump).
class Child {
 public:
  Child(const std::string& program, const std::vector<std::string>& args,
        const std::string& stdout_file = "") {
    int fds[2];
    if (pipe(fds) != 0) FAIL("pipe");
    pid_ = fork();
    if (pid_ == 0) {
      if (stdout_file.empty()) {
        dup2(fds[1], 1);
      } else {
        const int fd = open(stdout_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        dup2(fd, 1);
      }
      dup2(fds[1], 2);
      close(fds[0]);
      std::vector<char*> argv;
      argv.push_back(const_cast<char*>(program.c_str()));
      for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
      argv.push_back(nullptr);
      execvp(program.c_str(), argv.data());
      _exit(127);
    }
    close(fds[1]);
    fd_ = fds[0];
  }
  ~Child() { stop(); }
  Child(const Child&) = delete;
  Child& operator=(const Child&) = delete;
  [[nodiscard]] pid_t pid() const { return pid_; }
  // Reads until `text` shows up in the output, or the timeout.
  bool wait_for(const std::string& text, int timeout_ms) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms);
    while (output_.find(text) == std::string::npos) {
      const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                            end - std::chrono::steady_clock::now())
                            .count();
      if (left <= 0 || !read_some(static_cast<int>(left))) return false;
    }
    return true;
  }
  // `sig` (SIGTERM), wait, collect the rest of the output; returns the exit status
  // (128 + signal when a signal ended it).
  int stop(int sig = SIGTERM) {
    if (pid_ <= 0) return status_;
    kill(pid_, sig);
    while (read_some(2000)) {
    }
    int st = 0;
    waitpid(pid_, &st, 0);
    close(fd_);
    pid_ = -1;
    status_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    return status_;
  }
  [[nodiscard]] const std::string& output() const { return output_; }

 private:
  bool read_some(int timeout_ms) {
    pollfd p{fd_, POLLIN, 0};
    if (poll(&p, 1, timeout_ms) <= 0) return false;
    char buf[4096];
    const ssize_t n = read(fd_, buf, sizeof buf);
    if (n <= 0) return false;
    output_.append(buf, static_cast<std::size_t>(n));
    return true;
  }
  pid_t pid_ = -1;
  int fd_ = -1;
  int status_ = -1;
  std::string output_;
};

inline Setup load(const char* rel) {
  config::Diagnostics d(rel);
  auto cfg = hal::backends::load_setup(test::source(rel), d);
  if (!cfg) FAIL(d.format_all().c_str());
  return std::move(*cfg);
}

// The backend of `cfg`, configured and activated (the test fails with the reason if not).
inline std::unique_ptr<hal::Backend> started(const Setup& cfg, hal::Clock& clock) {
  auto made = hal::backends::make_backend(cfg, clock);
  if (!made) FAIL(made.error().c_str());
  auto be = std::move(*made);
  Result<> r = be->configure();
  if (r.ok()) r = be->activate();
  if (!r.ok()) FAIL(r.error().c_str());
  return be;
}

inline std::string sim_program() {
  return test::bin("sketch-sim");
}

inline void sleep_ms(int ms) {
  std::this_thread::sleep_for(std::chrono::milliseconds(ms));
}

// Lines of a candump log as "ID#DATA", without time, interface or direction.
inline std::vector<std::string> frames_of(const std::string& text) {
  std::vector<std::string> out;
  std::istringstream in(text);
  std::string line;
  while (std::getline(in, line)) {
    if (line.empty()) continue;
    can::CandumpEntry e;
    const can::CandumpParse p = can::parse_candump_line(line, e);
    if (!p.ok()) FAIL(("candump line '" + line + "': " + can::to_string(p.error)).c_str());
    out.push_back(can::to_text(e.frame));
  }
  return out;
}

}  // namespace sketchbot::test::hil
