#!/bin/bash
# No background trap: a synth rosette on white, black and grey backdrops, trained with no
# background option (the colour comes from the image borders), with the right --background and
# with the old default (black). Prints held-out PSNR and samples per ray for each run.
#   bench/background_trap.sh [WORK_DIR]      (env: PLANTNERF, W, H, IT, MODES="default right black")
set -euo pipefail
B=${PLANTNERF:-$(cd "$(dirname "$0")/.." && pwd)/build/bin/plantnerf}
WORK=${1:-/tmp/background_trap}
W=${W:-160}; H=${H:-120}; IT=${IT:-600}
mkdir -p "$WORK" && cd "$WORK"
for bg in 1,1,1 0,0,0 0.5,0.5,0.5; do
  d=bg_${bg//,/_}
  [ -d "$d" ] || "$B" synth -o "$d" --frames 60 --width "$W" --height "$H" --background "$bg" --no-video --quiet
  for mode in ${MODES:-default right black}; do
    extra=()
    [ "$mode" = right ] && extra=(--background "$bg")
    [ "$mode" = black ] && extra=(--background 0,0,0)
    rm -rf "${d}_$mode"
    start=$(date +%s.%N)
    "$B" train "$d" -o "${d}_$mode" --max-frames 30 --iters "$IT" --no-early-stop "${extra[@]}" --quiet >/dev/null
    wall=$(echo "$(date +%s.%N) - $start" | bc)
    python3 - "$d" "$mode" "$wall" <<'PY'
import json, sys
d, mode, wall = sys.argv[1], sys.argv[2], float(sys.argv[3])
s = json.load(open(f"{d}_{mode}/model/train_summary.json"))
c = json.load(open(f"{d}_{mode}/model/config.json"))
spr = s["samples_per_second"] / s["iterations_per_second"] / c["training"]["batch_rays"]
bg = ",".join(f"{x:.3f}" for x in c["training"]["background"])
print(f"{d:16s} {mode:8s} held-out {s['heldout_image_psnr']:.2f} dB  samples/ray {spr:.1f}  "
      f"occupancy {100 * s['occupied_fraction']:.1f} %  background {bg}  wall {wall:.0f} s")
PY
  done
done
