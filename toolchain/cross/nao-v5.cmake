# NAO V5 (and V4): Intel Atom Z530, 32-bit x86 (i686, -march=bonnell). Debian's
# crossbuild-essential-i386 by default, or Aldebaran's cross toolchain with SKETCHBOT_SYSROOT
# (and CMAKE_CXX_COMPILER). Tests run natively where the kernel runs 32-bit code, else under
# qemu-i386. docs/cross.md.
set(CMAKE_SYSTEM_PROCESSOR i686)
set(SKETCHBOT_TRIPLET i686-linux-gnu)
set(SKETCHBOT_MULTIARCH i386-linux-gnu)
set(SKETCHBOT_MARCH bonnell)
include(${CMAKE_CURRENT_LIST_DIR}/common.cmake)
# Can this kernel run a 32-bit x86 program? The cross C library's dynamic loader is one. The
# dynamically linked tests run on Debian's libc6:i386 (multiarch, the installer adds it) or the
# sysroot's C library.
execute_process(COMMAND /usr/i686-linux-gnu/lib/ld-linux.so.2 --version RESULT_VARIABLE _runs32
                OUTPUT_QUIET ERROR_QUIET)
if(_runs32 EQUAL 0 AND NOT SKETCHBOT_SYSROOT)
  unset(CMAKE_CROSSCOMPILING_EMULATOR)
elseif(SKETCHBOT_SYSROOT)
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-i386 -L ${SKETCHBOT_SYSROOT})
else()
  set(CMAKE_CROSSCOMPILING_EMULATOR qemu-i386)
endif()
