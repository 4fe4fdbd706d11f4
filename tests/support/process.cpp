#include "support/process.hpp"

#include <CppUTest/TestHarness.h>

#include <fcntl.h>
#include <pthread.h>
#include <sched.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>

extern char** environ;

namespace sketchbot::test {

namespace {
// Our own programs run through the target's emulator in a cross build; others (timeout, sh)
// are the build machine's.
std::vector<std::string> command_words(const std::string& program,
                                       const std::vector<std::string>& args) {
  std::vector<std::string> words = program.rfind(std::string(SKETCHBOT_BIN_DIR) + "/", 0) == 0
                                       ? target_command(program)
                                       : std::vector<std::string>{program};
  for (const auto& a : args) words.push_back(a);
  return words;
}
}  // namespace

ProcessResult run_process(const std::string& program, const std::vector<std::string>& args,
                          const std::string& stdin_text) {
  ProcessResult r;
  const std::string dir = temp_dir("proc");
  const std::string in_path = dir + "/in", out_path = dir + "/out", err_path = dir + "/err";
  std::ofstream(in_path, std::ios::binary) << stdin_text;
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 0, in_path.c_str(), O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 1, out_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err_path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  std::vector<std::string> words = command_words(program, args);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  pid_t pid = 0;
  const int rc = posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) {
    r.err = "posix_spawn failed for " + program;
    return r;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
  }
  if (WIFEXITED(status)) r.exit_code = WEXITSTATUS(status);
  r.out = read_file(out_path);
  r.err = read_file(err_path);
  std::filesystem::remove_all(dir);
  return r;
}

Background::Background(const std::string& program, const std::vector<std::string>& args,
                       const std::string& out_path, const std::string& err_path) {
  std::vector<std::string> words = command_words(program, args);
  std::vector<char*> argv;
  for (auto& w : words) argv.push_back(w.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  const std::string out = out_path.empty() ? "/dev/null" : out_path;
  const std::string err = err_path.empty() ? "/dev/null" : err_path;
  posix_spawn_file_actions_addopen(&fa, 1, out.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_addopen(&fa, 2, err.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = -1;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) == 0) pid_ = pid;
  posix_spawn_file_actions_destroy(&fa);
}

Background::~Background() {
  (void)wait();
}

void Background::signal(int sig) const {
  if (pid_ > 0) kill(pid_, sig);
}

bool Background::exited() {
  if (pid_ > 0) {
    int st = 0;
    if (waitpid(pid_, &st, WNOHANG) == pid_) {
      code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
      pid_ = -1;
    }
  }
  return pid_ <= 0;
}

int Background::wait() {
  if (pid_ > 0) {
    int st = 0;
    while (waitpid(pid_, &st, 0) < 0) {
    }
    code_ = WIFEXITED(st) ? WEXITSTATUS(st) : 128 + WTERMSIG(st);
    pid_ = -1;
  }
  return code_;
}

std::vector<std::string> target_command(const std::string& program) {
  // CTest passes the toolchain's CMAKE_CROSSCOMPILING_EMULATOR in SKETCHBOT_TEST_EMULATOR,
  // words separated by spaces.
  std::vector<std::string> words;
  if (const char* emu = std::getenv("SKETCHBOT_TEST_EMULATOR"); emu != nullptr) {
    std::istringstream in(emu);
    for (std::string w; in >> w;) words.push_back(w);
  }
  words.push_back(program);
  return words;
}

std::string bin(const std::string& name) {
  return std::string(SKETCHBOT_BIN_DIR) + "/" + name;
}
std::string source(const std::string& rel) {
  return std::string(SKETCHBOT_SOURCE_DIR) + "/" + rel;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

namespace {

#if defined(__SANITIZE_ADDRESS__) || defined(__SANITIZE_THREAD__)
constexpr bool kSanitized = true;
#elif defined(__has_feature)
#if __has_feature(address_sanitizer) || __has_feature(thread_sanitizer)
constexpr bool kSanitized = true;
#else
constexpr bool kSanitized = false;
#endif
#else
constexpr bool kSanitized = false;
#endif

bool emulated() {
  const char* emu = std::getenv("SKETCHBOT_TEST_EMULATOR");
  return emu != nullptr && *emu != '\0';
}

// Memory is locked outside the sanitizers (their shadow memory cannot be) and outside an
// emulator (qemu-user's own mappings, its translation buffer among them, are not the
// program's).
bool lock_here() {
  return !kSanitized && !emulated();
}

}  // namespace

bool realtime_here() {
  static bool said = false;
  if (geteuid() != 0) {
    if (!said) {
      std::fprintf(stderr, "note: real-clock runs at normal priority (not root)\n");
      said = true;
    }
    return false;
  }
  return true;
}

FifoScope::FifoScope(int priority) {
  if (!realtime_here()) return;
  sched_param old{};
  int policy = 0;
  if (pthread_getschedparam(pthread_self(), &policy, &old) != 0) return;
  sched_param p{};
  p.sched_priority = priority;
  if (pthread_setschedparam(pthread_self(), SCHED_FIFO, &p) != 0) return;
  old_policy_ = policy;
  old_priority_ = old.sched_priority;
}

FifoScope::~FifoScope() {
  if (old_policy_ < 0) return;
  sched_param p{};
  p.sched_priority = old_priority_;
  pthread_setschedparam(pthread_self(), old_policy_, &p);
}

std::vector<std::string> realtime_sim_args() {
  if (!realtime_here()) return {};
  std::vector<std::string> a = {"--priority", "60"};
  if (lock_here()) a.emplace_back("--lock-memory");
  return a;
}

std::string realtime_setup(const std::string& path, const std::string& dir) {
  if (!realtime_here()) return path;
  std::string text = read_file(path);
  auto set = [&](const std::string& key, const std::string& value) {
    const std::string at = "\n  " + key + ":";
    const auto k = text.find(at);
    if (k == std::string::npos) return;
    const auto v = k + at.size();
    const auto end = text.find_first_of("#\n", v);
    text.replace(v, end - v, " " + value + "  ");
  };
  set("priority", "50");
  set("lock_memory", lock_here() ? "true" : "false");
  const std::string out = dir + "/realtime-" + std::filesystem::path(path).filename().string();
  std::ofstream(out) << text;
  return out;
}

bool skip_under_emulator(const std::string& which, const char* why) {
  const char* emu = std::getenv("SKETCHBOT_TEST_EMULATOR");
  if (emu == nullptr || *emu == '\0') return false;
  if (!which.empty() && std::string(emu).find(which) == std::string::npos) return false;
  UT_PRINT(("skipped under " + (which.empty() ? std::string("an emulator") : which) + ": " + why)
               .c_str());
  return true;
}

std::string temp_dir(const std::string& tag) {
  std::string templ = (std::filesystem::temp_directory_path() / ("sketchbot-" + tag + "-XXXXXX"));
  char* made = mkdtemp(templ.data());
  return made != nullptr ? std::string(made) : std::string();
}

}  // namespace sketchbot::test
