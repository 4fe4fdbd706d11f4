#!/usr/bin/env bash
# sketch-draw: the whole job in one command. A picture → stroke plan (sketch-plan) → drawn by
# sketchd on the robot set-up of a config → overlay pictures and report (sketch-render), all in
# one output folder. docs/drawing.md.
set -euo pipefail

usage() {
  cat <<'EOF'
usage: tools/sketch-draw.sh IMAGE -o DIR [--config C] [--clock virtual|real] [-- SKETCH-PLAN OPTIONS...]

Prepares IMAGE for the set-up of C (default config/loopback.yaml: the simulated NAO arm),
draws it with sketchd (virtual clock by default: seconds of wall time; --clock real runs the
loop at wall-clock 100 Hz, with a progress line on a terminal), and writes into DIR:
  plan.yaml plan.svg plan-stats.json   the stroke plan, its preview, its statistics
  preview.png                          (a picture) the drawing as the pen draws it, beside it
  log.csv sketchd-stats.json           the execution log, the loop timing and stop reason
  overlay.svg overlay.png              planned against executed strokes
  report.txt report.json               the error per axis (the paper's Table 3), times, lengths
Options after -- go to sketch-plan (e.g. -- --mode border). The programs are taken from
$SKETCHBOT_BIN (default: build/default/bin next to this script's folder).
Exit status: sketchd's when it stopped early (docs/sketchd.md), else 0; 1 or 2 on bad input.
EOF
}

here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKETCHBOT_BIN:-$here/build/default/bin}"
image="" out="" config="$here/config/loopback.yaml" clock="virtual"
plan_args=()
while (($#)); do
  case "$1" in
    -h | --help) usage; exit 0 ;;
    -o) out="${2:?-o needs a folder}"; shift 2 ;;
    --config) config="${2:?--config needs a file}"; shift 2 ;;
    --clock) clock="${2:?--clock needs virtual or real}"; shift 2 ;;
    --) shift; plan_args=("$@"); break ;;
    -*) echo "sketch-draw: unknown option $1 (see --help)" >&2; exit 2 ;;
    *)
      if [[ -n "$image" ]]; then echo "sketch-draw: one image only" >&2; exit 2; fi
      image="$1"; shift ;;
  esac
done
[[ -n "$image" ]] || { echo "sketch-draw: no image given (see --help)" >&2; exit 2; }
[[ -n "$out" ]] || { echo "sketch-draw: no output folder given: -o DIR" >&2; exit 2; }
[[ "$clock" == virtual || "$clock" == real ]] || { echo "sketch-draw: --clock is virtual or real" >&2; exit 2; }
for p in sketch-plan sketchd sketch-render; do
  [[ -x "$bin/$p" ]] || { echo "sketch-draw: $bin/$p not built (cmake --workflow --preset default)" >&2; exit 2; }
done
mkdir -p "$out"

echo "== sketch-plan"
# A picture is compared with the paper's method and previewed beside the drawing; SVG line art
# has neither.
picture=(--compare --preview "$out/preview.png")
[[ "${image,,}" == *.svg ]] && picture=()
"$bin/sketch-plan" "$image" -o "$out/plan.yaml" --svg "$out/plan.svg" --stats "$out/plan-stats.json" \
  --config "$config" "${picture[@]}" "${plan_args[@]}"
echo "== sketchd ($clock clock)"
status=0
"$bin/sketchd" --config "$config" --plan "$out/plan.yaml" --clock "$clock" \
  --log "$out/log.csv" --stats "$out/sketchd-stats.json" || status=$?
if [[ ! -f "$out/log.csv" ]]; then
  echo "sketch-draw: sketchd wrote no log (exit $status)" >&2
  exit "$((status == 0 ? 1 : status))"
fi
echo "== sketch-render"
"$bin/sketch-render" --plan "$out/plan.yaml" --log "$out/log.csv" --stats "$out/sketchd-stats.json" \
  --config "$config" -o "$out" --title "sketchbot: $(basename "$image")"
files="plan.yaml plan.svg plan-stats.json"
[[ "${image,,}" == *.svg ]] || files+=" preview.png"
echo "== wrote $out: $files log.csv sketchd-stats.json overlay.svg overlay.png report.txt report.json"
exit "$status"
