#!/usr/bin/env bash
# motion-figures: the motion figures of docs/sketchd.md "Timed path" for stroke plans, one
# markdown row each: sketchd draws the plan on a config (virtual clock), sketch-render reads the
# log back. To compare two builds on the same plans, give the other build's programs with
# --sketchd (the log is read by this build's sketch-render either way).
#   tools/motion-figures.sh [--config C] [--sketchd PATH] PLAN.yaml...
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="${SKETCHBOT_BIN:-$here/build/default/bin}"
config="$here/config/loopback.yaml"
sketchd="$bin/sketchd"
plans=()
while (($#)); do
  case "$1" in
    --config) config="${2:?--config needs a file}"; shift 2 ;;
    --sketchd) sketchd="${2:?--sketchd needs a program}"; shift 2 ;;
    -h | --help) sed -n '2,7p' "$0"; exit 0 ;;
    -*) echo "motion-figures: unknown option $1" >&2; exit 2 ;;
    *) plans+=("$1"); shift ;;
  esac
done
((${#plans[@]})) || { echo "motion-figures: no plan given (see --help)" >&2; exit 2; }
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
# The number after "key": in a JSON text (the first one after `after`, if given).
num() {
  local text="$1" key="$2" after="${3:-}"
  [[ -n "$after" ]] && text="${text#*\"$after\"}"
  sed -n "s/.*\"$key\": *\(null\|-\?[0-9.]*\).*/\1/p" <<<"$text" | head -1
}
echo "| plan | controller s | hops | s per hop | pen down s | mean pen-down mm/s | tracking RMS mm | reference off plan mm | lowest hop (>= 6 mm) mm | lowest hop (all) mm |"
echo "|---|---|---|---|---|---|---|---|---|---|"
for p in "${plans[@]}"; do
  "$sketchd" --config "$config" --plan "$p" --clock virtual --log "$work/log.csv" \
    --stats "$work/stats.json" >"$work/sketchd.txt" 2>&1 || { cat "$work/sketchd.txt" >&2; exit 1; }
  "$bin/sketch-render" --plan "$p" --log "$work/log.csv" --stats "$work/stats.json" \
    -o "$work" >/dev/null
  r="$(tr -d '\n' <"$work/report.json")"
  printf '| %s | %s | %s | %s | %s | %s | %s | %s | %s | %s |\n' "$(basename "$(dirname "$p")")/$(basename "$p")" \
    "$(num "$r" controller)" "$(num "$r" hops)" "$(num "$r" hop_s)" "$(num "$r" pen_down_s)" \
    "$(num "$r" mean_down_speed_mm_s)" "$(num "$r" tracking_rms_mm)" \
    "$(num "$r" reference_off_plan_max_mm)" "$(num "$r" lowest_full_hop_mm)" "$(num "$r" lowest_hop_mm)"
done
