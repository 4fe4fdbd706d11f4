#!/usr/bin/env bash
# The test suites as a busy machine runs them: one CPU hog per core (a busy loop at ordinary
# priority, as a compiler or a browser would be) beside the README's test command, then ROUNDS
# rounds of the real-clock process suites (CTest labels system, workflow and realtime: the
# programs on the real clock, hal_nao's LoLA and DCM backends, hil_vcan). Nothing is retried:
# any failure fails the script. docs/reliability.md states the runs.
#
#   tests/load/run-under-load.sh [BUILD_DIR] [ROUNDS] [HOGS]
#   defaults: build/default 5 $(nproc)
#
# Run as root (as CI is), the real-clock tests run their loops and simulators at SCHED_FIFO
# with memory locked, as on a robot; otherwise they say they run at normal priority.
set -euo pipefail
BUILD=${1:-build/default}
ROUNDS=${2:-5}
HOGS=${3:-$(nproc)}
[ -f "$BUILD/CTestTestfile.cmake" ] || { echo "run-under-load: $BUILD is not a build with tests" >&2; exit 2; }

hogs=()
stop_hogs() { [ ${#hogs[@]} -eq 0 ] || kill "${hogs[@]}" 2>/dev/null || true; }
trap stop_hogs EXIT
for _ in $(seq "$HOGS"); do
  bash -c 'while :; do :; done' &
  hogs+=($!)
done
echo "run-under-load: $HOGS CPU hogs (pids ${hogs[*]}), $(nproc) cores, $(id -un)"

failed=0
run() {  # run LABEL ctest-args...: one ctest run, timed, its failures counted
  local what=$1 start end rc=0
  shift
  start=$(date +%s)
  ctest --test-dir "$BUILD" --output-on-failure "$@" >"$log_dir/$what.txt" 2>&1 || rc=$?
  end=$(date +%s)
  local summary
  summary=$(grep -E "tests passed|tests failed" "$log_dir/$what.txt" | tail -n 1 || true)
  printf 'run-under-load: %-28s %4d s  %s\n' "$what" "$((end - start))" "${summary:-no summary (exit $rc)}"
  if [ "$rc" -ne 0 ]; then
    failed=$((failed + 1))
    grep -E "^\s+[0-9]+ - |\*\*\*Failed|\*\*\*Timeout|Exception" "$log_dir/$what.txt" | sed 's/^/    /' || true
  fi
}
log_dir=$(mktemp -d /tmp/sketchbot-load.XXXXXX)
echo "run-under-load: logs in $log_dir"
# The README's test command's tests (cmake --workflow --preset test: ctest -LE soak -j2).
run readme -LE soak -j2
for r in $(seq "$ROUNDS"); do
  run "round-$r-of-$ROUNDS" -L 'system|workflow|realtime' -j2
done
if [ "$failed" -ne 0 ]; then
  echo "run-under-load: $failed of $((ROUNDS + 1)) runs failed (logs in $log_dir)" >&2
  exit 1
fi
echo "run-under-load: all $((ROUNDS + 1)) runs passed, nothing retried"
