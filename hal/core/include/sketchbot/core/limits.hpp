// Sizes every layer agrees on. Header only, the standard library alone.
#pragma once

#include <cstddef>

namespace sketchbot {

/// Most joints a set-up, a model or a backend handles; fixed-size arrays in the loop use it.
inline constexpr std::size_t kMaxJoints = 8;

}  // namespace sketchbot
