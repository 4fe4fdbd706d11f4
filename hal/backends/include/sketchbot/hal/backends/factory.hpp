// The backend factory (library hal_backends): a set-up's backend, built. The one place that
// links every backend; the set-up it reads is setup.hpp (hal_setup). Start-up code.
#pragma once

#include <memory>

#include "sketchbot/core/result.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/backends/setup.hpp"
#include "sketchbot/hal/clock.hpp"

namespace sketchbot::hal::backends {

/// The backend of a set-up, unconfigured (the caller runs the lifecycle), or why not (a backend
/// this build does not have). `clock` is the loop's (virtual for lock-step runs): backends keep
/// their time on it, simulations step to it, logs are stamped with it. It must outlive the
/// backend.
Result<std::unique_ptr<Backend>> make_backend(const Setup& s, Clock& clock);

}  // namespace sketchbot::hal::backends
