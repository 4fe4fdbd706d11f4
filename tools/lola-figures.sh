#!/usr/bin/env bash
# The LoLA figures of docs/nao.md: sketchd draws PLAN over LoLA against sketch-lola-sim (real
# clock, 12 ms packets), then sketch-render draws the overlay. Prints the reply latency after
# each packet (p50/p99/max against the 12 ms cycle), the tracking error and the simulator's
# counters. Run as root for SCHED_FIFO (the simulator at priority 60, sketchd at its config's 50);
# otherwise both run at normal priority and the figures say so.
#
#   tools/lola-figures.sh [BIN_DIR] [OUT_DIR] [PLAN]
#   defaults: build/default/bin build/out/lola examples/plans/house.yaml
set -euo pipefail
BIN=${1:-build/default/bin}
OUT=${2:-build/out/lola}
PLAN=${3:-examples/plans/house.yaml}
here=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
mkdir -p "$OUT"
sock="$OUT/robocup"
sed "s|lola_socket: /tmp/robocup |lola_socket: $sock|" "$here/config/nao-v6.yaml" >"$OUT/nao-v6.yaml"
chrt=()
if [ "$(id -u)" -eq 0 ] && command -v chrt >/dev/null; then chrt=(chrt -f 60); fi
"${chrt[@]}" "$BIN/sketch-lola-sim" --socket "$sock" --config "$OUT/nao-v6.yaml" --once --stats "$OUT/sim.json" \
  --record "$OUT/received.csv" 2>"$OUT/sim.txt" &
sim=$!
for _ in $(seq 100); do grep -q ready "$OUT/sim.txt" 2>/dev/null && break; sleep 0.05; done
rc=0
"$BIN/sketchd" --config "$OUT/nao-v6.yaml" --plan "$PLAN" --log "$OUT/log.csv" \
  --stats "$OUT/stats.json" >"$OUT/sketchd.txt" 2>&1 || rc=$?
wait "$sim" || true
[ "$rc" -eq 0 ] || { cat "$OUT/sketchd.txt" >&2; echo "lola-figures: sketchd exited $rc" >&2; exit 1; }
mkdir -p "$OUT/render"
"$BIN/sketch-render" --plan "$PLAN" --log "$OUT/log.csv" -o "$OUT/render" --stats "$OUT/stats.json" \
  --config "$OUT/nao-v6.yaml" --title "house over LoLA (sketch-lola-sim)" >/dev/null
echo "scheduling: ${chrt[*]:-normal (not root)}"
grep -E "^(sketchd:|loop:|tick interval|tracking|lola:)" "$OUT/sketchd.txt"
tail -n 1 "$OUT/sim.txt"
echo "overlay: $OUT/render/overlay.png"
