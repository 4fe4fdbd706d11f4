#!/bin/sh
# Hardware-in-the-loop on real vcan: runs tests/hil/hil-inside.sh where a vcan0 exists.
#
#   run-hil.sh BIN_DIR [SHIM.so]
#   SKETCHBOT_HIL_GROUP=HilCia402 run-hil.sh ...   runs one test group only
#
# 1. The host has vcan (vcan0 up, or it can be created): run the HIL suite directly.
# 2. Else, Debian's user-mode Linux (linux.uml) is installed: boot it with the host's file
#    system as its root (hostfs), load can, can-raw, can-dev and vcan from
#    /usr/lib/uml/modules/, bring up vcan0, run the suite inside, report back through a
#    host folder (SHIM.so: tests/hil/uml_xstate_shim.cpp, needed on hosts with AMX).
# 3. Else: exit 77 (CTest: skipped) — or 1 when SKETCHBOT_HIL_REQUIRED=1 (CI).
set -eu
BIN_DIR=$(cd "$1" && pwd)
SHIM=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)

if ip link show vcan0 >/dev/null 2>&1 ||
   { modprobe vcan 2>/dev/null && ip link add dev vcan0 type vcan 2>/dev/null; }; then
  ip link set up vcan0 2>/dev/null || true
  echo "run-hil: host vcan0"
  exec "$HERE/hil-inside.sh" "$BIN_DIR"
fi

UML=$(command -v linux.uml || true)
if [ -z "$UML" ] || [ ! -d /usr/lib/uml/modules ]; then
  echo "run-hil: SKIP: no vcan on this host and no user-mode Linux (apt-get install user-mode-linux kmod can-utils iproute2)"
  [ "${SKETCHBOT_HIL_REQUIRED:-0}" = 1 ] && exit 1
  exit 77
fi

OUT=$(mktemp -d /tmp/sketchbot-hil.XXXXXX)
trap 'rm -rf "$OUT"' EXIT
echo "run-hil: booting user-mode Linux ($UML), results in $OUT"
# Unknown kernel parameters of the form key=value reach init as environment variables.
PRELOAD=""
[ -n "$SHIM" ] && PRELOAD="$SHIM"
# User-mode Linux keeps its one CPU's time in host processes that hand the CPU to each other in
# turn (its kernel and the guest's processes). Where this is root (as CI is) they run at
# SCHED_FIFO 40 on the host, as the host of a real-time guest would, pinned to one host CPU, and
# the CPUs are kept out of deep idle states meanwhile (/dev/cpu_dma_latency = 0, as sketchd's
# real-time loop does), so that other work on the machine (two CPU hogs in
# tests/load/run-under-load.sh) does not stall the CAN peers inside it. Measured on 2 cores
# (a virtual machine), 300 cycles of HilCia402's drive test, TPDOs after their 6 ms wait:
#   FIFO 40, idle, no latency hold:          95-120 of 300
#   FIFO 40 + latency hold, two hogs:        99-119 of 300 (each hand-off woke a CPU running a
#                                            hog, through an interrupt to the other CPU)
#   FIFO 40 + latency hold + pinned, 2 hogs: 0 of 300, the suite as fast as on an idle machine
# Elsewhere at normal priority, said so.
CHRT=""
if [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null 2>&1; then
  PIN=""
  last_cpu=$(($(nproc) - 1))
  if command -v taskset >/dev/null 2>&1 && [ "$last_cpu" -gt 0 ]; then
    PIN="taskset -c $last_cpu"
  fi
  CHRT="$PIN chrt -f ${SKETCHBOT_HIL_PRIORITY:-40}"
  echo "run-hil: user-mode Linux at SCHED_FIFO ${SKETCHBOT_HIL_PRIORITY:-40} on the host${PIN:+, on CPU $last_cpu}"
  if [ -w /dev/cpu_dma_latency ]; then
    exec 3>/dev/cpu_dma_latency
    printf '\000\000\000\000' >&3
  fi
else
  echo "run-hil: user-mode Linux at normal priority on the host (not root)"
fi
start=$(date +%s)
# shellcheck disable=SC2086
LD_PRELOAD="$PRELOAD" timeout 240 $CHRT "$UML" mem=768M root=/dev/root rootfstype=hostfs rootflags=/ rw \
  init="$HERE/uml-init.sh" con=null con0=fd:0,fd:1 \
  SKETCHBOT_HIL_BIN="$BIN_DIR" SKETCHBOT_HIL_OUT="$OUT" SKETCHBOT_HIL_DIR="$HERE" \
  SKETCHBOT_HIL_GROUP="${SKETCHBOT_HIL_GROUP:-}" \
  </dev/null >"$OUT/console.txt" 2>&1 || true
end=$(date +%s)
if [ ! -f "$OUT/rc" ]; then
  echo "run-hil: user-mode Linux did not report back; its console said:"
  grep -v '^ *\[<' "$OUT/console.txt" | tail -40
  exit 1
fi
cat "$OUT/log"
rc=$(cat "$OUT/rc")
echo "run-hil: user-mode Linux run took $((end - start)) s, suite exit code $rc"
exit "$rc"
