// LD_PRELOAD shim for Debian 12's user-mode Linux (6.1) on hosts whose CPUs have a large
// XSAVE area (AMX, AVX-512): UML sets a tracee's extended FP state with PTRACE_SETREGSET
// NT_X86_XSTATE and a buffer of its own compile-time size, and the host kernel refuses any
// size but its full XSAVE size with EFAULT, so UML panics at boot ("ptrace set fp regs
// failed, errno = 14"). This reads the tracee's full state, overlays the part UML gave and
// writes the full size back. On hosts where the sizes agree it is a pass-through.
// Test infrastructure only (tests/hil/run-hil.sh); never linked into product code.
#include <dlfcn.h>
#include <elf.h>
#include <sys/ptrace.h>
#include <sys/uio.h>

#include <cstdarg>
#include <cstring>

namespace {
using PtraceFn = long (*)(enum __ptrace_request, ...);
alignas(64) unsigned char g_full[1 << 16];
}  // namespace

extern "C" long ptrace(enum __ptrace_request request, ...) {
  va_list ap;
  va_start(ap, request);
  const pid_t pid = va_arg(ap, pid_t);
  void* addr = va_arg(ap, void*);
  void* data = va_arg(ap, void*);
  va_end(ap);
  static PtraceFn real = reinterpret_cast<PtraceFn>(dlsym(RTLD_NEXT, "ptrace"));
  if (request == PTRACE_SETREGSET && reinterpret_cast<long>(addr) == NT_X86_XSTATE &&
      data != nullptr) {
    const auto* given = static_cast<const iovec*>(data);
    iovec full{g_full, sizeof g_full};
    if (real(PTRACE_GETREGSET, pid, addr, &full) == 0 && full.iov_len > given->iov_len) {
      std::memcpy(g_full, given->iov_base, given->iov_len);
      return real(PTRACE_SETREGSET, pid, addr, &full);
    }
  }
  return real(request, pid, addr, data);
}
