#include "sketchbot/rt/thread_settings.hpp"

#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cstdint>
#include <cstring>

namespace sketchbot::rt {

void prefault_stack(std::size_t bytes) noexcept {
  constexpr std::size_t kMax = 1024 * 1024;
  volatile unsigned char buf[kMax];
  const std::size_t n = bytes < kMax ? bytes : kMax;
  for (std::size_t i = 0; i < n; i += 4096) buf[i] = 0;
  asm volatile("" : : "r"(buf) : "memory");  // the writes are the point
}

Result<RealtimeReport> apply_realtime(const config::LoopConfig& loop) {
  RealtimeReport r;
  std::string refusal;
  auto refused = [&](const std::string& what, int err) {
    const std::string msg = what + ": " + std::strerror(err) +
                            (err == EPERM ? " (needs root, CAP_SYS_NICE / CAP_IPC_LOCK, or "
                                            "rtprio/memlock limits in /etc/security/limits.conf)"
                                          : "");
    if (loop.on_permission_denied == config::PermissionPolicy::refuse) {
      refusal = msg + "; loop.on_permission_denied is 'refuse'";
      return false;
    }
    r.warnings.push_back(msg);
    return true;
  };
  if (loop.lock_memory) {
    if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.applied.push_back("memory locked (mlockall)");
      prefault_stack();
    } else if (!refused("mlockall(MCL_CURRENT | MCL_FUTURE)", errno)) {
      return fail(refusal);
    }
  }
  if (loop.cpu >= 0) {
    cpu_set_t set;
    CPU_ZERO(&set);
    CPU_SET(static_cast<unsigned>(loop.cpu), &set);
    const int e = pthread_setaffinity_np(pthread_self(), sizeof set, &set);
    if (e == 0) {
      r.applied.push_back("pinned to CPU " + std::to_string(loop.cpu));
    } else if (!refused("CPU affinity " + std::to_string(loop.cpu), e)) {
      return fail(refusal);
    }
  }
  if (loop.priority > 0) {
    // Keep the CPUs out of deep idle states while we run, as cyclictest does by default:
    // waking from them costs tens of microseconds of latency. Held open until exit.
    static int dma_latency_fd = -1;
    if (dma_latency_fd < 0) {
      dma_latency_fd = ::open("/dev/cpu_dma_latency", O_WRONLY | O_CLOEXEC);
      const std::int32_t zero = 0;
      if (dma_latency_fd >= 0 && ::write(dma_latency_fd, &zero, sizeof zero) == sizeof zero) {
        r.applied.push_back("CPU idle states limited (/dev/cpu_dma_latency = 0 us)");
      } else {
        r.warnings.push_back(std::string("/dev/cpu_dma_latency: ") + std::strerror(errno) +
                             " (deep CPU idle states add wake-up latency)");
      }
    }
    sched_param p{};
    p.sched_priority = loop.priority;
    const int e = pthread_setschedparam(pthread_self(), SCHED_FIFO, &p);
    if (e == 0) {
      r.applied.push_back("SCHED_FIFO priority " + std::to_string(loop.priority));
    } else if (!refused("SCHED_FIFO priority " + std::to_string(loop.priority), e)) {
      return fail(refusal);
    }
  }
  return r;
}

}  // namespace sketchbot::rt
