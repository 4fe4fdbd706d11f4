#include "bring_up.hpp"

#include <signal.h>

#include <cstdio>

#include "cli_support.hpp"

namespace sketchbot::tools {

int BringUp::make_backend(const hal::backends::Setup& setup, const char* program) {
  auto made = hal::backends::make_backend(setup, clock());
  if (!made) {
    std::fprintf(stderr, "%s: %s\n", program, made.error().c_str());
    return 1;
  }
  return adopt(std::move(*made), program);
}

int BringUp::adopt(std::unique_ptr<hal::Backend> backend, const char* program) {
  backend_ = std::move(backend);
  if (const char* misfit = hal::clock_misfit(backend_->pacing(), !real_)) {
    std::fprintf(stderr, "%s: the %s clock does not fit backend %.*s: %s\n", program,
                 real_ ? "real" : "virtual", static_cast<int>(backend_->name().size()),
                 backend_->name().data(), misfit);
    return 2;
  }
  return 0;
}

void BringUp::install_signals(void (*stop)(int), void (*pause)(int), void (*toggle)(int)) {
  install_arm_signals(stop, pause);
  if (toggle == nullptr) return;
  struct sigaction pa {};
  sigemptyset(&pa.sa_mask);
  pa.sa_handler = toggle;
  pa.sa_flags = SA_RESTART;
  sigaction(SIGUSR1, &pa, nullptr);
}

int BringUp::power_up(const char* program) {
  hal::Backend& b = *backend_;
  if (const Result<> c = b.configure(); !c) {
    std::fprintf(stderr, "%s: configure: %s\n", program, c.error().c_str());
    b.close();
    return 1;
  }
  if (const Result<> a = b.activate(); !a) {
    std::fprintf(stderr, "%s: activate: %s\n", program, a.error().c_str());
    (void)b.deactivate();
    b.close();
    return 1;
  }
  return 0;
}

void BringUp::power_down(const char* program) {
  hal::Backend& b = *backend_;
  const Result<> off = b.deactivate();
  b.close();
  if (!off) {
    std::fprintf(stderr,
                 "%s: the backend did not confirm its deactivation (%s): the actuators may still "
                 "be energised\n",
                 program, off.error().c_str());
  }
}

}  // namespace sketchbot::tools
