// A fixture for the CTest layering_catches_violations: offline code reaching the online layer.
// Never compiled.
#include "sketchbot/motion/timed_path.hpp"
#include "sketchbot/rt/loop.hpp"
