// A plan of four strokes of 40 mm or so (2 s each at 20 mm/s, about 15 s with the hops) for the
// tests that act on a drawing while it runs: a signal half a second into a stroke lands in it.
#pragma once

#include <array>
#include <vector>

namespace sketchbot::test {

inline const char* kFourStrokesPlan =
    "version: 1\nunits: m\nframe: table\nregion_m: {x: [0.0, 0.12], y: [0.0, 0.08]}\n"
    "strokes:\n"
    "  - points: [[0.020, 0.015], [0.060, 0.015]]\n"
    "  - points: [[0.020, 0.030], [0.040, 0.030], [0.040, 0.050]]\n"
    "  - points: [[0.060, 0.030], [0.080, 0.050], [0.100, 0.030]]\n"
    "  - points: [[0.070, 0.060], [0.110, 0.060]]\n";

/// The same strokes as polylines (table metres).
inline std::vector<std::vector<std::array<double, 2>>> four_strokes() {
  return {{{0.020, 0.015}, {0.060, 0.015}},
          {{0.020, 0.030}, {0.040, 0.030}, {0.040, 0.050}},
          {{0.060, 0.030}, {0.080, 0.050}, {0.100, 0.030}},
          {{0.070, 0.060}, {0.110, 0.060}}};
}

}  // namespace sketchbot::test
