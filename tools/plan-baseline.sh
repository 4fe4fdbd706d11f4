#!/bin/bash
# tools/plan-baseline.sh BUILD OUTDIR: every bundled picture and drawing through sketch-plan
# (29 runs: defaults, a robot set-up, --compare, a 120 s budget, border mode, SVG at its actual
# size, and six bad inputs), with the plan, SVG, stats, preview, printed text, messages and exit
# code of each in OUTDIR, timings scrubbed. Two builds' OUTDIRs compared with `diff -r` show
# whether a change altered any plan (docs/history.md, "Structure step three").
set -u
if [ $# -ne 2 ]; then echo "usage: $0 BUILD OUTDIR" >&2; exit 2; fi
root=$(cd "$(dirname "$0")/.." && pwd)
SP=$(realpath "$1")/bin/sketch-plan
O=$2
rm -rf "$O"; mkdir -p "$O"; O=$(realpath "$O")
img=$root/examples/images
drw=$root/examples/drawings
cfg=$root/config
run() {  # name args...
  local n=$1; shift
  (cd "$O" && "$SP" "$@" -o "$n.yaml" --svg "$n.svg" --stats "$n.json" > "$n.out" 2> "$n.err"
   echo "rc $?" >> "$n.err")
  sed -i -E 's/("(load|edges|trace|map|cleanup|order|faces|total|ms)": )[-0-9.e]+/\1T/g; s/[0-9.]+ ms/T ms/g; s/(prep time +)[0-9.]+/\1T/; s/(load|edges|trace|map|clean-up|order) [0-9.]+/\1 T/g' \
    "$O/$n.json" "$O/$n.out" 2>/dev/null
}
for f in "$img"/*; do
  b=$(basename "${f%.*}"); [ "$b" = README ] && continue
  run "$b" "$f" --preview "$b.png"
  run "$b-cfg" "$f" --config "$cfg/loopback.yaml"
done
run chelsea-compare "$img/chelsea.jpg" --compare
run astronaut-compare "$img/astronaut.jpg" --compare
run house-compare "$img/house.png" --compare
run astro-120 "$img/astronaut.jpg" --time-budget 120
run hopper-tone "$img/hopper.jpg" --mode tone --config "$cfg/nao-v6.yaml"
run text-border "$img/text.png" --mode border --order greedy
run flower "$drw/flower.svg"
run flower-actual "$drw/flower.svg" --actual-size --config "$cfg/cia402-arm.yaml"
run thermo "$drw/thermometer.svg" --config "$cfg/nao-v5.yaml"
run bad1 "$img/house.png" --frobnicate
run bad2 "$img/house.png" --compare --mode x
run bad3 "$drw/flower.svg" --compare
run bad4 nonexist.png
run bad5 "$img/house.png" --hatch-pitch-mm 0.3
run bad6 "$img/house.png" --config nonexist.yaml
"$SP" --help > "$O/help.txt"
