#!/bin/bash
# The protocol benchmark (issue 9 acceptance 3: paper Tables 6, 7 and 10 in docs/results.md), one
# command, resumable:
#
#   bench/make_protocol_benchmark.sh [stage…]   stages (default: all, in this order):
#     synth     10 base plants p00…p09 = synth/plant_000…009 (`plantnerf synth-batch --species mixed`, seeded: 4 rosette,
#               3 strap-leaf, 3 compound-leaf), each a hand-held-like video of 120 frames at 128×128
#               with motion blur and sensor noise (synth's defaults), with known poses
#     runs      per base plant the configurations below, each a plant project
#               `plantnerf run video.mp4 -o <plant>_<config> --n N --strategy S --preset P
#               --poses-from <base plant> --iters $ITERS --to uncertainty` (select → pose → train →
#               uncertainty maps with K = 20); fixed iteration count, fixed seeds: the results do not
#               depend on the machine's load. JOBS runs at once, 1 thread each, under nice -n 19.
#               Configuration-major order, so the reference and N = 15 / 50 finish first:
#                 ref            N = 30, VISAR, bench/presets/protocol_fast.json, variant full
#                 n15, n50       N = 15 / 50, otherwise as ref
#                 uniform        evenly spaced frames (--strategy uniform), otherwise as ref
#                 no_dropout, mse, no_anneal, no_distortion
#                                the training ablations: bench/presets/protocol_<variant>.json
#                 balanced       bench/presets/protocol_balanced.json, same iteration count
#     manifest  manifest.json in the benchmark format of core/eval (every finished project, with
#               base_plant, n_frames, selection, preset, variant, species)
#     eval      `plantnerf eval $W --folds 5 -o $RESULTS`
#
# Environment: W (benchmark folder, default /work/bench/protocol), RESULTS (default
# /work/bench/results/protocol), PLANTNERF (default build-bench/bin/plantnerf), ITERS (500: the 90 runs fit in ~1 h of the loaded 2-core machine),
# JOBS (2), CONFIGS (default: every configuration, in the order above).
# Work data lives outside the repository. A finished project (maps/residuals.bin present) is never
# redone; a half-finished one resumes (plantnerf run skips its done stages).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=${W:-/work/bench/protocol}
RESULTS=${RESULTS:-/work/bench/results/protocol}
PLANTNERF=${PLANTNERF:-$ROOT/build-bench/bin/plantnerf}
ITERS=${ITERS:-500}; JOBS=${JOBS:-2}
CONFIGS=${CONFIGS:-ref n15 n50 uniform no_dropout mse no_anneal no_distortion balanced}
STAGES=${*:-synth runs manifest eval}
SYN=$W/synth
BASES=$(printf 'p%02d ' $(seq 0 9))
mkdir -p "$W/presets/base"
# The benchmark's presets: bench/presets/protocol_*.json, copied into $W/presets at the first run;
# their parents "fast" / "balanced" are pinned to resources/presets/ of that commit
# (PLANTNERF_PRESET_DIR), so later preset edits do not change the benchmark.
for f in fast balanced paper; do
  [ -f "$W/presets/base/$f.json" ] || cp "$ROOT/resources/presets/$f.json" "$W/presets/base/$f.json"
done
for f in "$ROOT"/bench/presets/protocol_*.json; do
  [ -f "$W/presets/$(basename "$f")" ] || cp "$f" "$W/presets/"
done
[ -f "$W/COMMIT" ] || git -C "$ROOT" rev-parse --short HEAD > "$W/COMMIT"
export PLANTNERF_PRESET_DIR=$W/presets/base PLANTNERF ITERS W SYN
log() { echo "[$(date -u +%T)] $*"; }

# The run flags of a configuration.
config_flags() {
  case $1 in
  ref) echo "--n 30 --strategy visar --preset $W/presets/protocol_fast.json" ;;
  n15) echo "--n 15 --strategy visar --preset $W/presets/protocol_fast.json" ;;
  n50) echo "--n 50 --strategy visar --preset $W/presets/protocol_fast.json" ;;
  uniform) echo "--n 30 --strategy uniform --preset $W/presets/protocol_fast.json" ;;
  balanced) echo "--n 30 --strategy visar --preset $W/presets/protocol_balanced.json" ;;
  no_dropout | mse | no_anneal | no_distortion) echo "--n 30 --strategy visar --preset $W/presets/protocol_$1.json" ;;
  *) echo "unknown configuration $1" >&2; return 2 ;;
  esac
}
export -f config_flags

# One project: <base>_<config>. The load average before and after goes into load.txt (timings of
# the training stage are only comparable at a similar load).
one_run() {
  local base=$1 config=$2 d=$W/$1_$2 src=$SYN/plant_0${1#p}  # p07 → synth/plant_007
  [ -f "$d/maps/residuals.bin" ] && return 0
  mkdir -p "$d"
  echo "start $(date -u +%T) $(cut -d' ' -f1-3 /proc/loadavg)" >> "$d/load.txt"
  # shellcheck disable=SC2046
  if nice -n 19 "$PLANTNERF" --threads 1 run "$src/video.mp4" -o "$d" $(config_flags "$config") \
       --poses-from "$src" --iters "$ITERS" --background 1,1,1 --K 20 --to uncertainty \
       >> "$d/run.log" 2>&1 && [ -f "$d/maps/residuals.bin" ]; then
    echo "end $(date -u +%T) $(cut -d' ' -f1-3 /proc/loadavg)" >> "$d/load.txt"
    echo "[$(date -u +%T)] $base $config done: $(grep -m1 'Training ended' "$d/run.log" | cut -c1-120)"
  else
    echo "[$(date -u +%T)] $base $config FAILED (see $d/run.log)"
  fi
}
export -f one_run

for stage in $STAGES; do
  case $stage in
  synth)
    if [ ! -f "$SYN/manifest.json" ]; then
      "$PLANTNERF" synth-batch --count 10 --species mixed --seed 9 --frames 120 --width 128 --height 128 \
        -o "$SYN.tmp" | tail -n 1
      mv "$SYN.tmp" "$SYN"
    fi ;;
  runs)
    log "runs: $ITERS iterations, $JOBS at a time, configurations: $CONFIGS"
    for c in $CONFIGS; do config_flags "$c" > /dev/null; for b in $BASES; do echo "$b $c"; done; done |
      xargs -P "$JOBS" -L 1 bash -c 'one_run "$0" "$1"' ;;
  manifest) python3 "$ROOT/bench/protocol_manifest.py" "$W" "$ITERS" ;;
  eval)
    mkdir -p "$RESULTS"
    "$PLANTNERF" eval "$W" --folds 5 -o "$RESULTS" | tee "$RESULTS/eval.log" | tail -n 5 ;;
  *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
log done
