#!/usr/bin/env bash
# Wake-up latency of sketchd's loop against cyclictest, interleaved on the same machine at the
# same priority and CPU: ROUNDS rounds of (sketch-jitter N cycles, cyclictest N cycles), then
# the median over rounds of each one's p50 / p99 and the ratio. Needs root (SCHED_FIFO) and
# cyclictest (Debian package rt-tests). cyclictest's main thread (a 10 ms usleep loop) runs, by
# default, on the measured CPU, and on this kind of VM that lowers the measured latency by
# 10-40 us (docs/jitter.md); MAIN_CPU puts it elsewhere, as sketch-jitter has no such thread.
#
#   tools/jitter-compare.sh [BIN_DIR] [CONFIG] [ROUNDS] [N] [PRIORITY] [CPU] [MAIN_CPU]
#   defaults: build/default/bin config/loopback.yaml 5 1000 80 1 0 (MAIN_CPU "same": CPU)
#   PLOT=FILE.svg: after the rounds, one more sketch-jitter run draws its histograms with the
#   last round's cyclictest histogram overlaid (sketch-jitter --plot --overlay).
set -euo pipefail
BIN=${1:-build/default/bin}
CONFIG=${2:-config/loopback.yaml}
ROUNDS=${3:-5}
N=${4:-1000}
PRIO=${5:-80}
CPU=${6:-1}
MAIN=${7:-0}
[ "$MAIN" = same ] && MAIN=$CPU
command -v cyclictest >/dev/null || { echo "jitter-compare: cyclictest not found (apt-get install rt-tests)" >&2; exit 1; }
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
median() { sort -n | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }
for r in $(seq 1 "$ROUNDS"); do
  "$BIN/sketch-jitter" --config "$CONFIG" --cycles "$N" --priority "$PRIO" --cpu "$CPU" --mlock \
    --stats "$tmp/sj$r.json" >"$tmp/sj$r.txt" 2>&1
  cyclictest -m -p "$PRIO" -a "$CPU" --mainaffinity="$MAIN" -i 10000 -l "$N" -q -h 20000 \
    >"$tmp/ct$r.txt" 2>"$tmp/ct$r.err"
  # sketch-jitter: the JSON's wake_latency block; cyclictest: percentiles of its histogram.
  sed -n 's/.*"wake_latency": {[^}]*"p50_us": \([0-9.]*\), "p99_us": \([0-9.]*\).*/\1 \2/p' \
    "$tmp/sj$r.json" >>"$tmp/sj.txt"
  sed -n 's/.*"compute": {[^}]*"p50_us": \([0-9.]*\), "p99_us": \([0-9.]*\).*/\1 \2/p' \
    "$tmp/sj$r.json" >>"$tmp/cp.txt"
  awk '!/^#/ && NF==2 {n+=$2; c[$1+0]=$2} END {t=0; for (i=0;i<20000;i++) {t+=c[i];
       if (!a && t>=0.5*n) a=i+1; if (!b && t>=0.99*n) b=i+1}; print a, b}' "$tmp/ct$r.txt" >>"$tmp/ct.txt"
  echo "round $r: sketch-jitter wake p50/p99 $(tail -1 "$tmp/sj.txt") us, compute $(tail -1 "$tmp/cp.txt") us; cyclictest p50/p99 $(tail -1 "$tmp/ct.txt") us"
done
sj50=$(cut -d' ' -f1 "$tmp/sj.txt" | median); sj99=$(cut -d' ' -f2 "$tmp/sj.txt" | median)
ct50=$(cut -d' ' -f1 "$tmp/ct.txt" | median); ct99=$(cut -d' ' -f2 "$tmp/ct.txt" | median)
cp50=$(cut -d' ' -f1 "$tmp/cp.txt" | median); cp99=$(cut -d' ' -f2 "$tmp/cp.txt" | median)
echo "median over $ROUNDS rounds of $N cycles (priority $PRIO, CPU $CPU, cyclictest's main thread on CPU $MAIN):"
echo "  wake-up latency p50: sketch-jitter $sj50 us, cyclictest $ct50 us"
echo "  wake-up latency p99: sketch-jitter $sj99 us, cyclictest $ct99 us, ratio $(awk "BEGIN {printf \"%.2f\", $sj99/$ct99}")"
echo "  compute (wake -> commands written) p50 $cp50 us, p99 $cp99 us"
if [ -n "${PLOT:-}" ]; then
  "$BIN/sketch-jitter" --config "$CONFIG" --cycles "$N" --priority "$PRIO" --cpu "$CPU" --mlock \
    --plot "$PLOT" --overlay "cyclictest=$tmp/ct$ROUNDS.txt" >/dev/null
  echo "plot: $PLOT (one more sketch-jitter run, with round $ROUNDS's cyclictest histogram)"
fi
