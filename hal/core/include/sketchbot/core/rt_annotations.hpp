// Markers for the hard loop, checked by RealtimeSanitizer (the `rtsan` preset, clang 22).
//
//   SKETCHBOT_NONBLOCKING       on a hard-loop entry point (after noexcept, before override):
//                               [[clang::nonblocking]] under -fsanitize=realtime, so every
//                               allocation, lock or blocking call made in it, or in anything it
//                               calls, is reported at run time; empty in every other build.
//   SKETCHBOT_RT_BLOCKING_OK(why)  a statement opening a scope where blocking is the point:
//                               the loop's own pacing sleep, a backend's own device I/O, the
//                               virtual clock's wait for the log writer. `why` documents it.
//
// docs/reliability.md lists where the exemptions are and why.
#pragma once

#if defined(__clang__) && defined(__has_feature)
#if __has_feature(realtime_sanitizer)
#define SKETCHBOT_RTSAN 1
#endif
#endif

#ifdef SKETCHBOT_RTSAN
#include <sanitizer/rtsan_interface.h>
#define SKETCHBOT_NONBLOCKING [[clang::nonblocking]]
#define SKETCHBOT_RT_CONCAT2(a, b) a##b
#define SKETCHBOT_RT_CONCAT(a, b) SKETCHBOT_RT_CONCAT2(a, b)
#define SKETCHBOT_RT_BLOCKING_OK(why) \
  const __rtsan::ScopedDisabler SKETCHBOT_RT_CONCAT(sketchbot_rt_ok_, __LINE__)
#else
#define SKETCHBOT_NONBLOCKING
#define SKETCHBOT_RT_BLOCKING_OK(why) static_cast<void>(0)
#endif
