# Shared by the robot toolchain files (toolchain/cross/*.cmake), after each has set
#   SKETCHBOT_TRIPLET    the GNU triplet of the target's compiler (aarch64-linux-gnu, ...)
#   SKETCHBOT_MULTIARCH  Debian's multiarch directory of its libraries (i386-linux-gnu, ...)
#   SKETCHBOT_MARCH      the -march of the robot's CPU
#
# Where the target's libraries come from:
#   default            Debian multiarch: `toolchain/install-deps.sh <target>` installs the
#                      target's -dev packages (libyaml-dev:arm64, libcpputest-dev:arm64, ...)
#                      beside the build machine's; Debian's cross compilers search
#                      /usr/lib/<multiarch> and /usr/include themselves.
#   SKETCHBOT_SYSROOT  a whole target root instead (Aldebaran's cross toolchain, a board's
#                      image): CMAKE_SYSROOT, and pkg-config inside it.
# CMAKE_CROSSCOMPILING_EMULATOR (set by each file) runs the target's tests; CTest adds it to
# every test, and the tests that start our programs read it from SKETCHBOT_TEST_EMULATOR.
set(CMAKE_SYSTEM_NAME Linux)

set(SKETCHBOT_SYSROOT "$ENV{SKETCHBOT_SYSROOT}"
    CACHE PATH "A whole target root (Aldebaran's ctc, a board image); empty: Debian multiarch")

if(NOT CMAKE_C_COMPILER)
  set(CMAKE_C_COMPILER ${SKETCHBOT_TRIPLET}-gcc)
endif()
if(NOT CMAKE_CXX_COMPILER)
  set(CMAKE_CXX_COMPILER ${SKETCHBOT_TRIPLET}-g++)
endif()
set(CMAKE_C_FLAGS_INIT "-march=${SKETCHBOT_MARCH}")
set(CMAKE_CXX_FLAGS_INIT "-march=${SKETCHBOT_MARCH}")
# The C++ runtime goes into every binary: the robot has an older (or no) libstdc++.
set(CMAKE_EXE_LINKER_FLAGS_INIT "-static-libstdc++ -static-libgcc")
set(CMAKE_LIBRARY_ARCHITECTURE ${SKETCHBOT_MULTIARCH})

if(SKETCHBOT_SYSROOT)
  set(CMAKE_SYSROOT "${SKETCHBOT_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH "${SKETCHBOT_SYSROOT}")
  set(CMAKE_FIND_ROOT_PATH_MODE_PROGRAM NEVER)
  set(CMAKE_FIND_ROOT_PATH_MODE_LIBRARY ONLY)
  set(CMAKE_FIND_ROOT_PATH_MODE_INCLUDE ONLY)
  # Eigen (header only) may come from the build machine.
  set(CMAKE_FIND_ROOT_PATH_MODE_PACKAGE BOTH)
  set(ENV{PKG_CONFIG_SYSROOT_DIR} "${SKETCHBOT_SYSROOT}")
  set(ENV{PKG_CONFIG_LIBDIR}
      "${SKETCHBOT_SYSROOT}/usr/lib/${SKETCHBOT_MULTIARCH}/pkgconfig:${SKETCHBOT_SYSROOT}/usr/lib/pkgconfig:${SKETCHBOT_SYSROOT}/usr/share/pkgconfig")
else()
  # pkg-config sees the target's .pc files only.
  set(ENV{PKG_CONFIG_LIBDIR} "/usr/lib/${SKETCHBOT_MULTIARCH}/pkgconfig:/usr/share/pkgconfig")
endif()
