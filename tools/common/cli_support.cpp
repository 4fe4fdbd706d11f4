#include "cli_support.hpp"

#include "sketchbot/core/json_writer.hpp"
#include "sketchbot/rt/thread_settings.hpp"

#include <fcntl.h>
#include <signal.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iterator>

namespace sketchbot::tools {

void install_arm_signals(void (*stop)(int), void (*pause)(int)) {
  struct sigaction sa {};
  sigemptyset(&sa.sa_mask);
  sa.sa_handler = stop;
  for (const int s : {SIGINT, SIGTERM, SIGHUP, SIGQUIT}) sigaction(s, &sa, nullptr);
  struct sigaction pa {};
  sigemptyset(&pa.sa_mask);
  pa.sa_flags = SA_RESTART;
  pa.sa_handler = pause != nullptr ? pause : SIG_IGN;
  sigaction(SIGTSTP, &pa, nullptr);
  struct sigaction ign {};
  sigemptyset(&ign.sa_mask);
  ign.sa_handler = SIG_IGN;
  for (const int s : {SIGTTIN, SIGTTOU, SIGPIPE}) sigaction(s, &ign, nullptr);
}

void apply_simulator_realtime(const char* program, int priority, bool lock_memory) {
  if (priority <= 0 && !lock_memory) return;
  config::LoopConfig loop;
  loop.priority = priority;
  loop.lock_memory = lock_memory;
  loop.on_permission_denied = config::PermissionPolicy::warn;
  const auto r = rt::apply_realtime(loop);
  if (!r.ok()) {  // only under policy refuse, which is not this one
    std::fprintf(stderr, "%s: %s\n", program, r.error().c_str());
    return;
  }
  for (const std::string& a : r->applied) std::fprintf(stderr, "%s: %s\n", program, a.c_str());
  for (const std::string& w : r->warnings) {
    std::fprintf(stderr, "%s: warning: %s\n", program, w.c_str());
  }
}

Result<std::vector<double>> parse_number_row(std::string_view line, bool allow_non_finite) {
  std::vector<double> row;
  std::size_t field = 0;
  while (true) {
    const std::size_t comma = line.find(',');
    std::string_view f = line.substr(0, comma);
    while (!f.empty() && std::isspace(static_cast<unsigned char>(f.front()))) f.remove_prefix(1);
    while (!f.empty() && std::isspace(static_cast<unsigned char>(f.back()))) f.remove_suffix(1);
    ++field;
    if (f.empty()) {
      return fail("field " + std::to_string(field) + " is empty");
    }
    if (f.front() == '+') f.remove_prefix(1);
    double v = 0;
    const auto [end, ec] = std::from_chars(f.data(), f.data() + f.size(), v);
    if (ec != std::errc() || end != f.data() + f.size()) {
      return fail("field " + std::to_string(field) + " '" + std::string(f) + "' is not a number");
    }
    if (!allow_non_finite && !std::isfinite(v)) {
      return fail("field " + std::to_string(field) + " is not finite");
    }
    row.push_back(v);
    if (comma == std::string_view::npos) break;
    line.remove_prefix(comma + 1);
  }
  return row;
}

bool looks_like_header(std::string_view line) {
  bool letter = false;
  for (char c : line) letter = letter || std::isalpha(static_cast<unsigned char>(c)) != 0;
  return letter && !parse_number_row(line, true).ok();
}

namespace {

// Writes content to a new temporary file beside path; returns its name.
Result<std::string> write_temporary(const std::string& path, std::string_view content) {
  const std::filesystem::path target(path);
  std::string tmp =
      (target.parent_path().empty() ? std::filesystem::path(".") : target.parent_path()).string() +
      "/." + target.filename().string() + ".tmp-XXXXXX";
  const int fd = mkstemp(tmp.data());
  if (fd < 0) {
    return fail(path + ": cannot create a temporary file: " + std::strerror(errno));
  }
  const char* p = content.data();
  std::size_t left = content.size();
  while (left > 0) {
    const ssize_t n = ::write(fd, p, left);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int e = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return fail(path + ": write failed: " + std::strerror(e));
    }
    p += n;
    left -= static_cast<std::size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    const int e = errno;
    ::unlink(tmp.c_str());
    return fail(path + ": cannot flush: " + std::strerror(e));
  }
  ::chmod(tmp.c_str(), 0644);
  return tmp;
}

}  // namespace

std::optional<hal::backends::Setup> load_setup_or_report(const std::string& path) {
  config::Diagnostics diag(path);
  auto setup = hal::backends::load_setup(path, diag);
  if (!setup) std::fputs(diag.format_all().c_str(), stderr);
  return setup;
}

std::string json_quote(std::string_view value) {
  return JsonWriter().value(value).str();
}

std::string fmt(const char* f, double v) {
  char b[64];
  std::snprintf(b, sizeof b, f, v);
  return b;
}

std::string read_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return {};
  return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
}

Result<> write_file_atomically(const std::string& path, std::string_view content) {
  return write_files_atomically({{path, std::string(content)}});
}

Result<> write_files_atomically(const std::vector<std::pair<std::string, std::string>>& files) {
  std::vector<std::string> tmps;
  for (const auto& [path, content] : files) {
    Result<std::string> tmp = write_temporary(path, content);
    if (!tmp) {
      for (const std::string& t : tmps) ::unlink(t.c_str());
      return Error{tmp.error()};
    }
    tmps.push_back(std::move(*tmp));
  }
  for (std::size_t i = 0; i < files.size(); ++i) {
    if (::rename(tmps[i].c_str(), files[i].first.c_str()) != 0) {
      const std::string err =
          files[i].first + ": cannot rename into place: " + std::strerror(errno);
      for (std::size_t k = i; k < tmps.size(); ++k) ::unlink(tmps[k].c_str());
      // Files renamed before this one are complete; take them back so nothing of this set stays.
      for (std::size_t k = 0; k < i; ++k) ::unlink(files[k].first.c_str());
      return fail(err);
    }
  }
  return ok();
}

}  // namespace sketchbot::tools
