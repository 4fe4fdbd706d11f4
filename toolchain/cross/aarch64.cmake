# aarch64-linux-gnu, for CAN arms on single-board computers (Raspberry Pi 4/5, Jetson, ...):
# Debian's crossbuild-essential-arm64, tests under qemu-aarch64. docs/cross.md.
set(CMAKE_SYSTEM_PROCESSOR aarch64)
set(SKETCHBOT_TRIPLET aarch64-linux-gnu)
set(SKETCHBOT_MULTIARCH aarch64-linux-gnu)
set(SKETCHBOT_MARCH armv8-a)
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
# Dynamically linked tests run on the target's C library: the sysroot's, or Debian's libc6:arm64
# (multiarch, the installer adds it). Not the cross compiler's copy in /usr/aarch64-linux-gnu:
# its loader would pick up the multiarch libc6 of another version through ld.so.cache, and
# threads hang.
if(SKETCHBOT_SYSROOT)
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64 -L ${SKETCHBOT_SYSROOT})
else()
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-aarch64)
endif()
