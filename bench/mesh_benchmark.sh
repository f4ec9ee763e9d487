#!/usr/bin/env bash
# Mesh benchmark (issue 7, docs/results.md "Meshes, traits and guidance"): for each trained synth
# plant of the bench (bench/make_benchmark.sh writes /work/bench/plants/<name>/{model,gt_mesh.ply}
# and lists finished plants in READY), extract the filtered and unfiltered meshes with q̂ from a
# calibration store built from ANOTHER plant (leave-one-out), and compare both with the GT mesh
# (bench_mesh: Chamfer, F-score at τ_F = 1 % of the GT bbox diagonal, traits, per-region table).
#
#   bench/mesh_benchmark.sh [out_dir] [tau] [rule]      (defaults: /work/mesh-runs/synth, 0.8, halfwidth)
#   env: BIN (folder with plantnerf and bench_mesh), PLANTS (bench plants), THREADS (1), RES (192)
# Writes <out>/<plant>_<rule>_<tau>/{mesh/,plant.metrics.json,plant_unfiltered.metrics.json} and
# prints one table row per plant.
set -euo pipefail
OUT=${1:-/work/mesh-runs/synth}
TAU=${2:-0.8}
RULE=${3:-halfwidth}
BIN=${BIN:-$(dirname "$0")/../build/bin}
PLANTS=${PLANTS:-/work/bench/plants}
THREADS=${THREADS:-1}
RES=${RES:-192}
mapfile -t READY < <(cat "$PLANTS/READY")
if [ "${#READY[@]}" -lt 2 ]; then echo "need at least 2 finished plants in $PLANTS/READY" >&2; exit 1; fi
mkdir -p "$OUT"
echo "| plant | q̂(0.1) from | removed / inside pts | Chamfer filt / unfilt | F filt / unfilt | height filt / unfilt / GT | hull vol filt / unfilt / GT | area filt / unfilt / GT |"
echo "|---|---|---|---|---|---|---|---|"
for i in "${!READY[@]}"; do
  p=${READY[$i]}
  cal_plant=${READY[$(( (i + 1) % ${#READY[@]} ))]}
  cal="$OUT/cal_$cal_plant"
  [ -f "$cal/calibration.json" ] || "$BIN/plantnerf" --quiet --threads "$THREADS" calibrate --plants "$PLANTS/$cal_plant" -o "$cal" > /dev/null
  proj="$OUT/${p}_${RULE}_${TAU}"
  "$BIN/plantnerf" --quiet --threads "$THREADS" mesh "$proj" --checkpoint "$PLANTS/$p/model/checkpoint.bin" \
      --cal "$cal" --units m --filter-rule "$RULE" --tau "$TAU" --resolution "$RES" > /dev/null
  for m in plant plant_unfiltered; do
    "$BIN/bench_mesh" --rec "$proj/mesh/$m.ply" --gt "$PLANTS/$p/gt_mesh.ply" --samples 100000 > "$proj/$m.metrics.json"
  done
  python3 - "$proj" "$p" "$cal_plant" <<'PY'
import json, sys
proj, p, cal = sys.argv[1:]
t = json.load(open(f"{proj}/mesh/traits.json"))
f = json.load(open(f"{proj}/plant.metrics.json"))
u = json.load(open(f"{proj}/plant_unfiltered.metrics.json"))
s = t["summary"]
def m(d, k): return d["metrics"][k] if d.get("metrics") else float("nan")
print(f"| {p} | {cal} ({t['q_hat']:.3g}) | {s['points_filtered']} / {s['points_inside']} | "
      f"{m(f,'chamfer')*1000:.2f} / {m(u,'chamfer')*1000:.2f} mm | {m(f,'f_score'):.3f} / {m(u,'f_score'):.3f} | "
      f"{f['traits_rec']['height']*1000:.1f} / {u['traits_rec']['height']*1000:.1f} / {f['traits_gt']['height']*1000:.1f} mm | "
      f"{f['traits_rec']['hull_volume']*1e6:.0f} / {u['traits_rec']['hull_volume']*1e6:.0f} / {f['traits_gt']['hull_volume']*1e6:.0f} cm³ | "
      f"{f['traits_rec']['surface_area']*1e4:.0f} / {u['traits_rec']['surface_area']*1e4:.0f} / {f['traits_gt']['surface_area']*1e4:.0f} cm² |")
PY
done
