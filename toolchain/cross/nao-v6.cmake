# NAO V6: Intel Atom E3845 (Silvermont), x86-64. The build machine's own compiler tuned for it
# (-march=silvermont), or Aldebaran's cross toolchain with SKETCHBOT_SYSROOT (and
# CMAKE_CXX_COMPILER). Tests run natively (an x86-64 build machine runs Silvermont code).
# docs/cross.md.
set(CMAKE_SYSTEM_PROCESSOR x86_64)
set(SKETCHBOT_TRIPLET x86_64-linux-gnu)
set(SKETCHBOT_MULTIARCH x86_64-linux-gnu)
set(SKETCHBOT_MARCH silvermont)
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
# The target's packages are the build machine's own (Debian amd64).
