#!/usr/bin/env bash
# tone-figures: the tone and portrait figures of docs/sketch-plan.md, one markdown row per photo:
# the plan within the default budget (600 s), the whole tone, the reference hatching (4 levels on
# a 1 mm grid, sketch-plan --compare), and the shortest budget at which this plan's blurred SSIM
# reaches the reference's (bisection on --time-budget, to 2 %), as a share of the reference's
# time. Extra options go to every sketch-plan run.
#   tools/tone-figures.sh [--config C] [PHOTO...] [-- SKETCH-PLAN OPTIONS...]
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKETCHBOT_BIN:-$here/build/default/bin}"
config="$here/config/loopback.yaml"
photos=() extra=()
while (($#)); do
  case "$1" in
    --config) config="${2:?--config needs a file}"; shift 2 ;;
    -h | --help) sed -n '2,8p' "$0"; exit 0 ;;
    --) shift; extra=("$@"); break ;;
    -*) echo "tone-figures: unknown option $1" >&2; exit 2 ;;
    *) photos+=("$1"); shift ;;
  esac
done
((${#photos[@]})) || photos=("$here"/examples/images/{astronaut,hopper,camera}.jpg)
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# The number after "key": in a JSON text (the first one after `after`, if given).
num() {
  local text="$1" key="$2" after="${3:-}"
  [[ -n "$after" ]] && text="${text#*\"$after\": }"
  { grep -o "\"$key\": *-\?[0-9.]*" <<<"$text" || true; } | head -1 | sed 's/.*: *//'
}
plan() {  # plan PHOTO BUDGET [options...] -> the stats
  local photo="$1" budget="$2"
  shift 2
  "$bin/sketch-plan" "$photo" -o "$work/p.yaml" --stats "$work/p.json" --config "$config" \
    --mode portrait --time-budget "$budget" --quiet "$@" "${extra[@]}"
  tr -d '\n' <"$work/p.json"
}
echo "| photo | 600 s: SSIM / corr / time | faces: SSIM / corr | whole tone: SSIM / time | reference: SSIM / time | this plan at the reference's SSIM: time, share |"
echo "|---|---|---|---|---|---|"
for photo in "${photos[@]}"; do
  s=$(plan "$photo" 600 --compare)
  tone="${s#*\"tone\": }"
  tone="${tone%%\"grid_hatching\"*}"
  ssim=$(num "$tone" ssim) corr=$(num "$tone" corr) t=$(num "$s" total estimate_s)
  fssim=$(num "$tone" ssim faces) fcorr=$(num "$tone" corr faces)
  gs=$(num "$s" ssim grid_hatching) gt=$(num "$s" estimate_s grid_hatching)
  w=$(plan "$photo" 0)
  ws=$(num "$w" ssim tone) wt=$(num "$w" total estimate_s)
  if awk -v a="$ws" -v b="$gs" 'BEGIN { exit !(a >= b) }'; then
    lo=0 hi="$wt"
    for _ in 1 2 3 4 5 6; do
      mid=$(awk -v a="$lo" -v b="$hi" 'BEGIN { printf "%.1f", (a + b) / 2 }')
      m=$(plan "$photo" "$mid" 2>/dev/null) || m='"tone": {"ssim": 0'
      if awk -v a="$(num "$m" ssim tone)" -v b="$gs" 'BEGIN { exit !(a >= b) }'; then hi="$mid"; else lo="$mid"; fi
    done
    at=$(awk -v h="$hi" -v g="$gt" 'BEGIN { printf "%.0f s, %.2f", h, h / g }')
  else
    at="not reached (whole tone $(awk -v a="$ws" -v b="$gs" 'BEGIN { printf "%.3f < %.3f", a, b }'))"
  fi
  printf '| %s | %.3f / %.3f / %.0f s | %s | %.3f / %.0f s | %.3f / %.0f s | %s |\n' \
    "$(basename "$photo")" "$ssim" "$corr" "$t" "${fssim:+$(printf '%.3f / %.3f' "$fssim" "$fcorr")}" \
    "$ws" "$wt" "$gs" "$gt" "$at"
done
