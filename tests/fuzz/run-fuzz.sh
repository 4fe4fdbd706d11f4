#!/usr/bin/env bash
# Runs the libFuzzer targets of a `fuzz` build (docs/reliability.md):
#
#   tests/fuzz/run-fuzz.sh BUILD_DIR SECONDS [TARGET...]
#
# For each target: first every seed (tests/fuzz/seeds/<target>/) and every kept regression
# input (tests/fuzz/regressions/<target>/) once, then SECONDS of fuzzing from them, two targets
# at a time (the machines have two cores). A crash, a leak, a timeout (10 s per input) or an
# out-of-memory (2 GB) fails the run; the input is left in BUILD_DIR/fuzz-out/<target>/ and the
# log names it. Keep each finding, once fixed, under tests/fuzz/regressions/<target>/.
set -uo pipefail
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
build=${1:?usage: run-fuzz.sh BUILD_DIR SECONDS [TARGET...]}
seconds=${2:?usage: run-fuzz.sh BUILD_DIR SECONDS [TARGET...]}
shift 2
targets=("$@")
[ ${#targets[@]} -gt 0 ] || targets=(fuzz_config fuzz_plan fuzz_log fuzz_candump fuzz_mit fuzz_image fuzz_svg fuzz_lola fuzz_canopen)
out="$build/fuzz-out"
mkdir -p "$out"

run_one() {
  local t=$1 bin="$build/bin/$1" work="$out/$1"
  rm -rf "$work"
  mkdir -p "$work/corpus" "$work/artifacts"
  if [ ! -x "$bin" ]; then
    echo "$t: $bin is missing (cmake --workflow --preset fuzz)" >"$work/log"
    return 1
  fi
  local inputs=("$here/seeds/$t")
  [ -d "$here/regressions/$t" ] && inputs+=("$here/regressions/$t")
  # 1. The seeds and regressions, each once (what every fix is held to).
  if ! "$bin" -runs=0 -timeout=10 -rss_limit_mb=2048 "${inputs[@]}" >"$work/log" 2>&1; then
    echo "$t: a seed or regression input fails" >>"$work/log"
    return 1
  fi
  # 2. Fuzzing: new inputs go to the work corpus, the committed folders are only read.
  "$bin" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=8192 \
    -print_final_stats=1 -artifact_prefix="$work/artifacts/" "$work/corpus" "${inputs[@]}" \
    >>"$work/log" 2>&1
}

status=0
pids=()
names=()
flush() {
  for i in "${!pids[@]}"; do
    if wait "${pids[$i]}"; then
      echo "${names[$i]}: ok ($(grep -m1 -o 'stat::number_of_executed_units: [0-9]*' \
        "$out/${names[$i]}/log" | grep -o '[0-9]*$') runs in ${seconds} s," \
        "$(find "$out/${names[$i]}/corpus" -type f | wc -l) new corpus inputs)"
    else
      status=1
      echo "${names[$i]}: FAILED; the end of $out/${names[$i]}/log:"
      tail -40 "$out/${names[$i]}/log"
      ls "$out/${names[$i]}/artifacts" 2>/dev/null
    fi
  done
  pids=()
  names=()
}
for t in "${targets[@]}"; do
  run_one "$t" &
  pids+=($!)
  names+=("$t")
  [ ${#pids[@]} -ge 2 ] && flush
done
flush
exit $status
