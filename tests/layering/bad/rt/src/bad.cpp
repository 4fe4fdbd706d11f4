// A fixture for the CTest layering_catches_violations: rt reaching a concrete backend and the
// programs' code. Never compiled.
#include "common/cli_support.hpp"
#include "sketchbot/hal/backend.hpp"
#include "sketchbot/hal/loopback/loopback_backend.hpp"
#include "sketchbot/rt/controller.hpp"
