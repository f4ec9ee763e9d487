#!/usr/bin/env bash
# The speed–accuracy curve of the presets (issue #5, acceptance 4): trains each preset on one synth
# plant at several wall-clock budgets and prints one table row per (preset, budget): iterations,
# it/s, samples/ray at the end, held-out PSNR (4096 fixed rays and the full held-out views) and
# held-out SSIM (full views, core/eval). Every run starts from scratch (no resume), so each row is
# what a user gets with `plantnerf train --time-budget B`.
#
# Usage: bench/speed_accuracy.sh [build-dir] [options]
#   --budgets "2m 5m 10m"       wall-clock budgets (plantnerf train --time-budget syntax)
#   --presets "fast balanced paper"
#   --plant DIR                 a synth plant folder (default: made once under --out: the rosette,
#                               seed 7, 34 frames at 400x400, white background, as docs/performance.md)
#   --size N                    image side of the default plant (default 400)
#   --out DIR                   where plants and models go (default /tmp/speed_accuracy)
#   --threads N                 training threads (default 2)
# The table is also written to <out>/speed_accuracy.tsv. Run it on an idle machine: wall-clock
# budgets measure the machine as much as the code.
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="$here/../build"
if [[ $# -gt 0 && "$1" != --* ]]; then build="$1"; shift; fi
budgets="2m 5m 10m"
presets="fast balanced paper"
plant=""
size=400
out="/tmp/speed_accuracy"
threads=2
while [[ $# -gt 0 ]]; do
  case "$1" in
    --budgets) budgets="$2"; shift 2 ;;
    --presets) presets="$2"; shift 2 ;;
    --plant) plant="$2"; shift 2 ;;
    --size) size="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    --threads) threads="$2"; shift 2 ;;
    *) echo "speed_accuracy.sh: unknown option '$1' (expected --budgets, --presets, --plant, --size, --out, --threads)" >&2; exit 2 ;;
  esac
done
bin="$build/bin/plantnerf"
[[ -x "$bin" ]] || { echo "speed_accuracy.sh: missing $bin: build the plantnerf target first" >&2; exit 1; }
command -v jq > /dev/null || { echo "speed_accuracy.sh: needs jq (apt-get install jq)" >&2; exit 1; }
mkdir -p "$out"
if [[ -z "$plant" ]]; then
  plant="$out/rosette7_${size}"
  if [[ ! -f "$plant/transforms.json" ]]; then
    echo "making the plant: synth --species rosette --seed 7 --frames 34 --width $size --height $size" >&2
    "$bin" -q synth --species rosette --seed 7 --frames 34 --width "$size" --height "$size" \
      --no-video -o "$plant" > /dev/null
  fi
fi
[[ -f "$plant/transforms.json" ]] || { echo "speed_accuracy.sh: $plant has no transforms.json" >&2; exit 1; }

tsv="$out/speed_accuracy.tsv"
printf "preset\tbudget\titerations\tit_per_s\tsamples_per_ray\theldout_psnr_rays\theldout_psnr_views\theldout_ssim\tseconds\n" > "$tsv"
printf "%-9s %7s %10s %7s %12s %14s %14s %8s\n" preset budget iterations "it/s" "samples/ray" \
  "PSNR rays dB" "PSNR views dB" SSIM
for preset in $presets; do
  for budget in $budgets; do
    model="$out/${preset}_${budget}"
    rm -rf "$model"
    "$bin" -q --threads "$threads" train "$plant" -o "$model" --preset "$preset" \
      --time-budget "$budget" --background 1,1,1 > "$model.log" 2>&1 ||
      { echo "speed_accuracy.sh: training $preset for $budget failed, see $model.log" >&2; exit 1; }
    s="$model/model/train_summary.json"
    spr="$(tail -n 1 "$model/model/train_log.csv" | grep -v '^step' | cut -d, -f7 || true)"
    row="$(jq -r --arg p "$preset" --arg b "$budget" --arg spr "${spr:-nan}" \
      '[$p, $b, .iterations, .iterations_per_second, $spr, .heldout_psnr, .heldout_image_psnr, .heldout_ssim, .seconds] | map(tostring) | join("\t")' "$s")"
    printf "%s\n" "$row" >> "$tsv"
    IFS=$'\t' read -r p b it ips spr_ psnr psnr_v ssim secs <<< "$row"
    printf "%-9s %7s %10s %7.2f %12s %14.2f %14.2f %8.4f\n" "$p" "$b" "$it" "$ips" "$spr_" "$psnr" \
      "${psnr_v/null/nan}" "${ssim/null/nan}"
  done
done
echo "table: $tsv; models and logs under $out" >&2
