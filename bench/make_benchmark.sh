#!/bin/bash
# The trained synth benchmark "synth12" (issue 6 acceptance 2 and 4; the plants that `plantnerf eval`
# (issue 9) and the mesh tables (issue 7) use), reproducible by one command:
#
#   bench/make_benchmark.sh [stage…]        stages (default: all, in this order):
#     synth     12 procedural plants (`plantnerf synth-batch --species mixed`: 4 rosette, 4 strap-leaf,
#               4 compound-leaf), 30 frames at 160×160, known poses imported into poses/, and
#               manifest.json in the benchmark format (synth-batch's own manifest is kept as
#               synth_manifest.json)
#     train     each plant: `plantnerf train --preset $PRESET --iters $ITERS --no-early-stop` (fixed seed,
#               fixed iteration count: the result does not depend on the machine's load), then
#               `plantnerf uncertainty --K 20` (maps/ with maps/residuals.bin of every held-out pixel);
#               JOBS plants at once, 1 thread each; READY lists the plants that are done
#     cal6      `plantnerf calibrate` / `plantnerf coverage` (every method) on the 6-plant subset
#               (plant_000–002 calibration → plant_003–005 test; one plant of each species in each)
#     cal12     all 12 plants: 6 → 6 by the manifest roles, and 4 plant-wise folds (9 calibration →
#               3 test plants, one per species); every plant is a test plant once
#     splits    all 20 splits of the 6-plant subset into 3 calibration + 3 test plants
#     sweepk    K ∈ {5, 10, 50} maps of the 6-plant subset from the same checkpoints (no retraining;
#               K = 20 is the main run)
#     sweepp    p ∈ {0.05, 0.2} retrained on 4 plants (2 calibration, 2 test; PJOBS at once, default 1);
#               p = 0.1 is the main run
#     timing    K = 20 render of a 400×400 view (bench_uncertainty timing, 2 threads)
#     tables    the Markdown tables of docs/results.md (bench/calibration_tables.py)
#
# Environment: W (work folder, default /work/bench), PLANTNERF (default build-bench/bin/plantnerf),
# BENCH (default build-bench/bin/bench_uncertainty), ITERS (training iterations, 1000), JOBS (2),
# PRESET (default $W/presets/fast_bench.json, written below).
# Work data lives outside the repository. A finished plant (maps/residuals.bin present) is never
# redone or rewritten; delete its folder to redo it.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
W=${W:-/work/bench}
PLANTNERF=${PLANTNERF:-$ROOT/build-bench/bin/plantnerf}
BENCH=${BENCH:-$ROOT/build-bench/bin/bench_uncertainty}
ITERS=${ITERS:-1000}; JOBS=${JOBS:-2}
STAGES=${*:-synth train cal6 cal12 splits sweepk sweepp timing tables}
P=$W/plants
ALL12=$(printf 'plant_%03d ' $(seq 0 11))
CAL6="plant_000 plant_001 plant_002"; TEST6="plant_003 plant_004 plant_005"; ALL6="$CAL6 $TEST6"
PSWEEP_CAL=${PSWEEP_CAL:-plant_000 plant_001}; PSWEEP_TEST=${PSWEEP_TEST:-plant_003 plant_004}
PRESET=${PRESET:-$W/presets/fast_bench.json}
export PLANTNERF ITERS P PRESET
# The benchmark preset: `fast` with the occupancy grid's warm-up cut from 16 to 4 updates (first pruning
# at step 80 instead of 272). The warm-up marches ~157 samples per ray against ~4 afterwards; on the
# shared, loaded 2-core machine the 16-update warm-up was ~2/3 of a plant's CPU time.
# The parent presets are pinned to the `fast` of commit 720f81e (what synth12 was trained with), so
# later edits of resources/presets/ do not change (or break) the benchmark: PLANTNERF_PRESET_DIR.
mkdir -p "$W/presets/base"
for f in fast balanced paper; do
  [ -f "$W/presets/base/$f.json" ] || git -C "$ROOT" show "720f81e:resources/presets/$f.json" > "$W/presets/base/$f.json"
done
export PLANTNERF_PRESET_DIR=$W/presets/base
[ -f "$W/presets/fast_bench.json" ] || cat > "$W/presets/fast_bench.json" <<'EOF'
{"parent": "fast", "description": "fast with the occupancy warm-up cut to 4 updates (bench/make_benchmark.sh)",
 "occupancy": {"warmup_updates": 4}}
EOF
log() { echo "[$(date -u +%T)] $*"; }
paths() { for p in "$@"; do echo -n "$P/$p "; done; }

# One plant: train (unless model/train_summary.json exists), uncertainty maps, READY entry. Any
# failure stops that plant (no READY entry, no maps/) and is reported.
one_plant() {
  local name=$1 d=$P/$1
  [ -f "$d/maps/residuals.bin" ] && return 0
  if [ ! -f "$d/model/train_summary.json" ]; then
    "$PLANTNERF" --threads 1 train "$d" --preset "$PRESET" --iters "$ITERS" --no-early-stop \
      --background 1,1,1 > "$d/train.log" 2>&1 || { echo "$name: train failed (see $d/train.log)"; return 1; }
  fi
  # maps/residuals.bin is written last and atomically: a plant without it is not done.
  "$PLANTNERF" --threads 1 uncertainty "$d" --K 20 > "$d/uncertainty.log" 2>&1 &&
    [ -f "$d/maps/residuals.bin" ] || { echo "$name: uncertainty failed (see $d/uncertainty.log)"; return 1; }
  ( flock 9; echo "$name" >> "$P/READY" ) 9> "$P/.ready.lock"
  echo "[$(date -u +%T)] $name done: $(grep -m1 '^Training ended' "$d/train.log" | cut -c1-160)"
}
export -f one_plant

for stage in $STAGES; do
  case $stage in
  synth)
    if [ ! -f "$P/synth_manifest.json" ]; then
      "$PLANTNERF" synth-batch --count 12 --species mixed --seed 1 --frames 30 --width 160 --height 160 \
        --no-video -o "$P" | tail -n 1
      mv "$P/manifest.json" "$P/synth_manifest.json"
    fi
    for p in $ALL12; do
      [ -f "$P/$p/poses/transforms.json" ] || "$PLANTNERF" -q pose "$P/$p" --from "$P/$p"
    done
    git -C "$ROOT" rev-parse --short HEAD > "$P/COMMIT"
    python3 - "$P" "$ITERS" <<'EOF'
import json, sys, os
P, iters = sys.argv[1], int(sys.argv[2])
s = json.load(open(os.path.join(P, "synth_manifest.json")))
six = {"plant_000", "plant_001", "plant_002", "plant_003", "plant_004", "plant_005"}
m = {"name": "synth12",
     "note": "12 procedural plants (4 per species), trained by bench/make_benchmark.sh; "
             "plant_000-002 (calibration) and plant_003-005 (test) are the 6-plant subset",
     "defaults": {"preset": "fast", "preset_file": "../presets/fast_bench.json",
                  "preset_overrides": {"occupancy": {"warmup_updates": 4}}, "n_frames": 30, "width": 160, "height": 160, "iters": iters,
                  "holdout_every": 8, "background": [1, 1, 1], "K": 20, "dropout": 0.1},
     "plants": [{"name": p["name"], "input": p["path"], "role": p["role"], "species": p["species"],
                 "seed": p["seed"], "n_frames": 30, "gt_mesh": p["path"] + "/gt_mesh.ply",
                 "subset6": p["name"] in six} for p in s["plants"]]}
tmp = os.path.join(P, "manifest.json.tmp")
json.dump(m, open(tmp, "w"), indent=1)
os.replace(tmp, os.path.join(P, "manifest.json"))
EOF
    ;;
  train)
    log "train + uncertainty, $ITERS iterations, $JOBS at a time"
    touch "$P/READY"
    printf '%s\n' $ALL12 | xargs -P "$JOBS" -I{} bash -c 'one_plant {}' ;;
  cal6)
    # `plantnerf coverage --cal-plants` evaluates every method of core/conformal (conformal, plant-level
    # risk control, uncalibrated MC-Dropout, and the aleatoric-only / epistemic-only baselines).
    mkdir -p "$W/results/folds"; cd "$W/results"
    "$PLANTNERF" -q calibrate --plants $(paths $CAL6) -o cal6 --preset fast --frames 30
    "$PLANTNERF" coverage --cal cal6 --plants $(paths $TEST6) -o coverage6_store.json > coverage6_store.txt
    "$PLANTNERF" coverage --cal-plants $(paths $CAL6) --plants $(paths $TEST6) -o evaluate6_K20.json > evaluate6_K20.txt ;;
  cal12)
    mkdir -p "$W/results/folds"; cd "$W/results"
    CAL12=$(python3 -c "import json;print(' '.join(p['name'] for p in json.load(open('$P/manifest.json'))['plants'] if p['role']=='calibration'))")
    TEST12=$(python3 -c "import json;print(' '.join(p['name'] for p in json.load(open('$P/manifest.json'))['plants'] if p['role']=='test'))")
    "$PLANTNERF" coverage --cal-plants $(paths $CAL12) --plants $(paths $TEST12) -o evaluate12_roles.json > evaluate12_roles.txt
    for f in 0 1 2 3; do  # fold f tests plants 3f, 3f+1, 3f+2 (one per species), calibrates on the other 9
      test=$(printf 'plant_%03d ' $((3*f)) $((3*f+1)) $((3*f+2)))
      cal=$(for p in $ALL12; do [[ " $test " == *" $p "* ]] || echo -n "$p "; done)
      "$PLANTNERF" -q coverage --cal-plants $(paths $cal) --plants $(paths $test) -o folds/evaluate_fold$f.json > /dev/null
    done ;;
  splits)
    mkdir -p "$W/results/splits"; cd "$W/results"
    for cal in "0 1 2" "0 1 3" "0 1 4" "0 1 5" "0 2 3" "0 2 4" "0 2 5" "0 3 4" "0 3 5" "0 4 5" \
               "1 2 3" "1 2 4" "1 2 5" "1 3 4" "1 3 5" "1 4 5" "2 3 4" "2 3 5" "2 4 5" "3 4 5"; do
      c=$(printf 'plant_%03d ' $cal)
      t=$(for p in $ALL6; do [[ " $c " == *" $p "* ]] || echo -n "$p "; done)
      "$PLANTNERF" -q coverage --cal-plants $(paths $c) --plants $(paths $t) -o "splits/evaluate_${cal// /}.json" > /dev/null
    done ;;
  sweepk)
    # Same checkpoints, other K: maps into $W/sweepk/K<k>/<plant>/maps (dropout-mask seed as for K = 20).
    cd "$W/results"
    for k in 5 10 50; do
      printf '%s\n' $ALL6 | xargs -P "$JOBS" -I{} sh -c "o=$W/sweepk/K$k/{}; mkdir -p \$o
        [ -f \$o/maps/residuals.bin ] || /usr/bin/time -f %e -o \$o/seconds \"$PLANTNERF\" --threads 1 uncertainty $P/{} --K $k \
          --no-heatmaps -o \$o/maps > \$o/uncertainty.log 2>&1"
      "$PLANTNERF" -q coverage --cal-plants $(for q in $CAL6; do echo -n "$W/sweepk/K$k/$q "; done) \
        --plants $(for q in $TEST6; do echo -n "$W/sweepk/K$k/$q "; done) -o evaluate6_K$k.json > /dev/null
    done ;;
  sweepp)
    # p needs retraining: PSWEEP_CAL + PSWEEP_TEST plants per p (same seed and iterations as the main
    # run; p = 0.1 is the main run). Tasks run plant by plant (both p of a plant first), PJOBS at once,
    # so a partial run still gives whole plants; the evaluation uses the plants that have both p done.
    mkdir -p "$W/presets" "$W/psweep"; cd "$W/results"
    for p in 0.05 0.2; do
      echo "{\"parent\": \"$PRESET\", \"description\": \"the benchmark preset with MC-Dropout p = $p\", \"field\": {\"dropout\": $p}}" \
        > "$W/presets/fast_p$p.json"
    done
    ORDER=$(paste -d" " <(printf "%s\n" $PSWEEP_CAL) <(printf "%s\n" $PSWEEP_TEST))  # cal, test, cal, test
    for q in $ORDER; do for p in 0.05 0.2; do echo "$p $q"; done; done | \
      xargs -P "${PJOBS:-1}" -L 1 sh -c "p=\$0; q=\$1; o=$W/psweep/p\$p/\$q; mkdir -p \$o
        [ -f \$o/model/train_summary.json ] || \"$PLANTNERF\" --threads 1 train $P/\$q -o \$o --preset $W/presets/fast_p\$p.json \
          --iters $ITERS --no-early-stop --background 1,1,1 > \$o/train.log 2>&1
        [ -f \$o/maps/residuals.bin ] || \"$PLANTNERF\" --threads 1 uncertainty $P/\$q --K 20 --no-heatmaps \
          --checkpoint \$o/model/checkpoint.bin -o \$o/maps > \$o/uncertainty.log 2>&1
        echo \"[\$(date -u +%T)] p=\$p \$q done\""
    done_p() { for q in "$@"; do [ -f "$W/psweep/p0.05/$q/maps/residuals.bin" ] && [ -f "$W/psweep/p0.2/$q/maps/residuals.bin" ] && echo -n "$q "; done; }
    PC=$(done_p $PSWEEP_CAL); PT=$(done_p $PSWEEP_TEST)
    echo "p sweep plants: calibration $PC, test $PT" | tee psweep_plants.txt
    for p in 0.05 0.2; do
      "$PLANTNERF" -q coverage --cal-plants $(for q in $PC; do echo -n "$W/psweep/p$p/$q "; done) \
        --plants $(for q in $PT; do echo -n "$W/psweep/p$p/$q "; done) -o evaluate4_p$p.json > /dev/null
    done
    "$PLANTNERF" -q coverage --cal-plants $(paths $PC) --plants $(paths $PT) -o evaluate4_p0.1.json > /dev/null ;;
  timing)
    cd "$W/results"
    uptime > timing_load.txt
    "$BENCH" timing "$P/plant_003" --size 400 --K 20 --repeats 1 --threads 2 > timing400_t2.json
    uptime >> timing_load.txt
    cat timing400_t2.json ;;
  tables) python3 "$ROOT/bench/calibration_tables.py" "$W" > "$W/results/tables.md"; cat "$W/results/tables.md" ;;
  *) echo "unknown stage $stage" >&2; exit 2 ;;
  esac
done
log done
