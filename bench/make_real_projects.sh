#!/bin/bash
# The real-data projects of docs/results.md "Real data" (issue 9 acceptance 3), one command,
# resumable: each dataset is trained with the `fast` preset for a fixed iteration count (the
# result does not depend on the machine's load; fox 500 ≈ its 2-minute idle run, ROMI virtual
# 1730 = its 2-minute idle run in docs/performance.md, ROMI real 1000), then `plantnerf uncertainty --K 20` writes
# maps/ and maps/residuals.bin of every held-out pixel; `plantnerf eval --real` reads them.
#
#   bench/make_real_projects.sh [name…]     names (default: all): fox romi_virtual romi_real
#     fox            ../shared/data/instant-ngp-fox, 30 of its 67 frames (evenly spaced), --downscale 4
#     romi_virtual   ../shared/data/romi-arabidopsis-virtual (18 views, exact cameras), --downscale 2
#     romi_real      ../shared/data/romi-arabidopsis-real (60 views, COLMAP poses from the ROMI
#                    metadata's colmap_camera), --downscale 4
#   Every 8th frame (0, 8, …) is held out (the trainer's default); black background (the preset's).
#
# Environment: W (projects, default /work/bench/real), DATA (default <repo>/../shared/data),
# PLANTNERF (default build-report/bin/plantnerf, copied to $W/bin first so rebuilds do not touch
# a running job), ITERS (overrides the per-dataset iteration count), JOBS (2 datasets at once), THREADS (per job, 1). Runs under nice.
# A project with maps/residuals.bin is done and never redone; delete its folder to redo it. A
# project whose training stopped early (Ctrl-C: model/checkpoint.bin with fewer iterations than
# its count) is resumed to that count (`plantnerf train … --resume`).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=${W:-/work/bench/real}
DATA=${DATA:-$ROOT/../shared/data}
PLANTNERF=${PLANTNERF:-$ROOT/build-report/bin/plantnerf}
JOBS=${JOBS:-2}; THREADS=${THREADS:-1}
NAMES=${*:-fox romi_virtual romi_real}
mkdir -p "$W/bin"
[ -x "$W/bin/plantnerf" ] || { cp "$PLANTNERF" "$W/bin/plantnerf"; git -C "$ROOT" rev-parse --short HEAD > "$W/bin/COMMIT"; }
BIN=$W/bin/plantnerf
log() { echo "[$(date -u +%T)] $*"; }

flags() {
  case $1 in
  fox) echo "$DATA/instant-ngp-fox --downscale 4 --max-frames 30" ;;
  romi_virtual) echo "$DATA/romi-arabidopsis-virtual --downscale 2" ;;
  romi_real) echo "$DATA/romi-arabidopsis-real --downscale 4" ;;
  *) echo "unknown dataset name $1 (expected fox, romi_virtual or romi_real)" >&2; return 1 ;;
  esac
}

# Training iterations of a dataset (ITERS overrides).
iters() {
  case $1 in
  fox) echo "${ITERS:-500}" ;;
  romi_virtual) echo "${ITERS:-1730}" ;;
  romi_real) echo "${ITERS:-1000}" ;;
  esac
}

one() {
  local name=$1 p=$W/$1 n; n=$(iters "$1")
  [ -f "$p/maps/residuals.bin" ] && { log "$name: done already"; return 0; }
  local f; f=$(flags "$name")
  mkdir -p "$p"
  local done_iters=0 resume=""
  if [ -f "$p/model/train_summary.json" ]; then
    done_iters=$(python3 -c "import json,sys; print(json.load(open(sys.argv[1]))['iterations'])" \
      "$p/model/train_summary.json")
  fi
  [ -f "$p/model/checkpoint.bin" ] && resume=--resume
  if [ "$done_iters" -lt "$n" ]; then
    log "$name: train ($n iterations${resume:+, resuming from $done_iters})"
    # shellcheck disable=SC2086
    nice -n 19 "$BIN" --threads "$THREADS" train $f -o "$p" --preset fast --iters "$n" \
      --no-early-stop $resume >> "$p/train.log" 2>&1 || { log "$name: training failed (see $p/train.log)"; return 1; }
  fi
  log "$name: uncertainty (K = 20)"
  nice -n 19 "$BIN" --threads "$THREADS" uncertainty "$p" --K 20 > "$p/uncertainty.log" 2>&1 ||
    { log "$name: uncertainty failed (see $p/uncertainty.log)"; return 1; }
  log "$name: $(tail -1 "$p/uncertainty.log")"
}

running=0
for name in $NAMES; do
  flags "$name" > /dev/null
  one "$name" &
  running=$((running + 1))
  if [ "$running" -ge "$JOBS" ]; then wait -n; running=$((running - 1)); fi
done
wait
log "projects in $W: $(ls -d "$W"/*/maps/residuals.bin 2>/dev/null | wc -l) with residuals"
