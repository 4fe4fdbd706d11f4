#!/usr/bin/env bash
# sketchd's hard loop under RealtimeSanitizer (the `rtsan` preset; docs/reliability.md):
#
#   tests/rtsan/run-rtsan.sh BUILD_DIR
#
# Runs BUILD_DIR/bin/sketchd through each loop path on the loopback and mock backends: a whole
# drawing with the log (every record pushed), a controlled stop (--cycles), SIGTERM on the real
# clock, a failed write, the hardware-paced tick, lost replies up to the feedback timeout, a
# stuck encoder's controlled stop, the overrun escalation and a pen change (parked, then
# SIGUSR1); and on CiA 402 drives (the
# loopback backend's cia402 protocol): a whole drawing and a drive's EMCY. Any allocation, lock or blocking
# call inside a SKETCHBOT_NONBLOCKING function is a report, which halts sketchd; the run fails
# on any report or on an exit code other than the path's own.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
src=$(cd "$here/../.." && pwd)
bin="${1:?usage: run-rtsan.sh BUILD_DIR}/bin/sketchd"
[ -x "$bin" ] || { echo "run-rtsan.sh: $bin is missing (cmake --workflow --preset rtsan)" >&2; exit 2; }
work=$(mktemp -d /tmp/sketchbot-rtsan.XXXXXX)
trap 'rm -rf "$work"' EXIT
export RTSAN_OPTIONS=halt_on_error=1:print_stats_on_exit=0
plan="$src/examples/plans/house.yaml"
failures=0

# A config: loopback.yaml with its backend block replaced by $2 (YAML lines).
config() {
  local out="$work/$1.yaml"
  awk -v repl="$2" '
    /^backend:/ { print "backend:"; print repl; skip = 1; next }
    skip && /^[a-z]/ { skip = 0 }
    !skip { print }' "$src/config/loopback.yaml" >"$out"
  echo "$out"
}

# run NAME EXPECTED_EXIT SIGNAL_AFTER_S ARGS...   (SIGNAL_AFTER_S: seconds to SIGTERM, or
# SIG@SECONDS for another signal, e.g. USR1@6)
run() {
  local name=$1 want=$2 after=$3
  shift 3
  "$bin" "$@" --log "$work/$name.csv" --stats "$work/$name.json" >"$work/$name.out" \
    2>"$work/$name.err" &
  local pid=$!
  if [ "$after" != 0 ]; then
    local sig=TERM at=$after
    case $after in *@*) sig=${after%@*} at=${after#*@} ;; esac
    sleep "$at"
    kill -"$sig" "$pid" 2>/dev/null
  fi
  wait "$pid"
  local got=$?
  if grep -q "RealtimeSanitizer" "$work/$name.err"; then
    echo "$name: RealtimeSanitizer report:"
    sed -n '1,40p' "$work/$name.err"
    failures=$((failures + 1))
  elif [ "$got" != "$want" ]; then
    echo "$name: exit $got, expected $want:"
    tail -n 5 "$work/$name.out" "$work/$name.err"
    failures=$((failures + 1))
  else
    echo "$name: clean (exit $got, $(($(wc -l <"$work/$name.csv") - 1)) cycles)"
  fi
}

# config/cia402-loopback.yaml with one simulated drive fault ($2).
cia402_fault() {
  local out="$work/$1.yaml"
  sed "s/^  sim_substep_s: 0.0005\$/  sim_substep_s: 0.0005\n  sim_faults: [$2]/" \
    "$src/config/cia402-loopback.yaml" >"$out"
  echo "$out"
}

loopback="$src/config/loopback.yaml"
run drawing 0 0 --config "$loopback" --plan "$plan" --clock virtual
run controlled-stop 0 0 --config "$loopback" --plan "$plan" --clock virtual --cycles 1500
run stuck-encoder 8 0 --config "$(config stuck '  type: loopback
  bus: inprocess
  silent_cycles: 5
  reply_timeout_s: 0.0015
  sim_faults:
    - {kind: stuck_encoder, joint: RShoulderPitch, after_frames: 1200}')" \
  --plan "$plan" --clock virtual
run sigterm-real-clock 3 1.5 --config "$(config real '  type: mock')" --plan "$plan" --clock real
run write-fault 4 0 --config "$(config wf '  type: mock
  mock: {write_fault_at_cycle: 300}')" --plan "$plan" --clock virtual
run lost-replies 5 0 --config "$(config drop '  type: mock
  mock: {drop_from_cycle: 400, drop_cycles: 10}')" --plan "$plan" --clock virtual
run hardware-tick 0 0 --config "$(config hw '  type: mock
  mock: {pacing: hardware, tick_s: 0.012}')" --plan "$plan" --cycles 300
run overruns 9 0 --config "$(config slow '  type: mock
  mock: {write_delay_s: 0.03, delay_from_cycle: 50, delay_cycles: 40}')" --plan "$plan" \
  --clock real
run cia402-drawing 0 0 --config "$src/config/cia402-loopback.yaml" --plan "$plan" --clock virtual
run cia402-emcy 4 0 --config "$(cia402_fault emcy '{kind: emcy, joint: elbow, after_frames: 3000}')" \
  --plan "$plan" --clock virtual
# A pen change on the real clock: parked from about 3 s, SIGUSR1 at 6 s goes on to the end.
cat >"$work/two-pen-plan.yaml" <<'EOF2'
version: 1
units: m
frame: table
pens:
  - {name: black, colour: black}
  - {name: red, colour: red}
strokes:
  - pen: 1
    points: [[0.030, 0.030], [0.050, 0.030]]
  - pen: 2
    points: [[0.050, 0.040], [0.030, 0.040]]
EOF2
run pen-change 0 USR1@6 --config "$(config pens '  type: mock')" --plan "$work/two-pen-plan.yaml" \
  --clock real
[ "$failures" -eq 0 ] && echo "rtsan: every path clean" && exit 0
echo "rtsan: $failures path(s) failed"
exit 1
