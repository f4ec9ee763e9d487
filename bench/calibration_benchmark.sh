#!/bin/bash
# Plant-wise conformal calibration benchmark of issue 6 (docs/results.md "MC-Dropout
# uncertainty and plant-wise conformal calibration"): 6 procedural rosettes (3 calibration,
# 3 test), 30 frames each at 160×120, `fast` preset with a shortened schedule, K-pass MC-Dropout
# maps of the held-out views (every 8th frame: 4 views, 76 800 rays per plant), then
# `plantnerf calibrate` / `plantnerf coverage`, a K sweep and a p sweep.
#
#   bench/calibration_benchmark.sh <work dir> [stage…]
#   stages (default all but maps): synth train residuals maps cal sweepk sweepp splits timing tables
#
# Environment: PLANTNERF (the CLI, default build/bin/plantnerf), BENCH (bench_uncertainty,
# default build/bin/bench_uncertainty), ITERS (100), BATCH (1024), BUDGET (s, 200), RAYS (2048 held-out rays per plant), JOBS (2
# plants trained at once, 1 thread each).
set -euo pipefail
W=${1:?work dir}; shift
STAGES=${*:-synth train residuals cal sweepk sweepp splits timing tables}
ROOT=$(cd "$(dirname "$0")/.." && pwd)
PLANTNERF=${PLANTNERF:-$ROOT/build/bin/plantnerf}
BENCH=${BENCH:-$ROOT/build/bin/bench_uncertainty}
ITERS=${ITERS:-100}; BATCH=${BATCH:-1024}; BUDGET=${BUDGET:-200}; JOBS=${JOBS:-2}; RAYS=${RAYS:-2048}
CAL="p1 p2 p3"; TEST="p4 p5 p6"; ALL="$CAL $TEST"
mkdir -p "$W"; cd "$W"
log() { echo "[$(date +%T)] $*"; }
train_all() { # model_dir dropout plants…
  local dir=$1 p=$2; shift 2
  local extra=""; [ "$p" != "-" ] && extra="--dropout $p"
  printf '%s\n' "$@" | xargs -P "$JOBS" -I{} sh -c \
    "$BENCH train {} --iters $ITERS --batch $BATCH --budget $BUDGET --threads 1 --quick --model-dir $dir $extra > {}/$dir.log 2>&1 && tail -1 {}/$dir.log"
}
for stage in $STAGES; do
  case $stage in
  synth)
    for i in 1 2 3 4 5 6; do
      [ -f p$i/transforms.json ] || "$PLANTNERF" synth --species rosette --seed $i --frames 30 \
        --width 160 --height 120 --no-video -o p$i > /dev/null
    done ;;
  train) log "train p=0.1"; train_all model - $ALL ;;
  maps)  # full-view maps of every held-out view (slow on a loaded machine)
    for p in $ALL; do log "maps $p K=20"; "$BENCH" maps $p --K 20 --threads 2 | tail -1; done ;;
  residuals)  # residual files from RAYS fixed random held-out rays per plant
    for p in $ALL; do "$BENCH" residuals $p --K 20 --rays $RAYS --threads 2; done ;;
  cal)
    "$PLANTNERF" calibrate --plants $CAL -o cal --preset fast --frames 30
    "$PLANTNERF" coverage --cal cal --plants $TEST --alpha 0.05,0.1,0.15,0.2 -o coverage.json
    "$BENCH" evaluate --cal $CAL --test $TEST > evaluate_K20.json ;;
  sweepk)
    for k in 5 10 50; do
      for p in $ALL; do "$BENCH" residuals $p --K $k --rays $RAYS --maps-dir maps_K$k --threads 2; done
      "$BENCH" evaluate --cal $CAL --test $TEST --maps-dir maps_K$k > evaluate_K$k.json
    done ;;
  sweepp)
    # p needs retraining: one calibration plant (p1) and one test plant (p4) per p (time).
    for p in 0.05 0.2; do
      d=model_p$p; log "train p=$p"; train_all $d $p p1 p4
      for q in p1 p4; do "$BENCH" residuals $q --K 20 --rays $RAYS --model-dir $d --maps-dir maps_p$p --threads 2; done
      "$BENCH" evaluate --cal p1 --test p4 --maps-dir maps_p$p > evaluate_p$p.json
    done
    "$BENCH" evaluate --cal p1 --test p4 > evaluate_p0.1.json ;;
  splits)  # every split of the 6 plants into 3 calibration + 3 test plants
    mkdir -p splits
    for cal in "p1 p2 p3" "p1 p2 p4" "p1 p2 p5" "p1 p2 p6" "p1 p3 p4" "p1 p3 p5" "p1 p3 p6" "p1 p4 p5" \
               "p1 p4 p6" "p1 p5 p6" "p2 p3 p4" "p2 p3 p5" "p2 p3 p6" "p2 p4 p5" "p2 p4 p6" "p2 p5 p6" \
               "p3 p4 p5" "p3 p4 p6" "p3 p5 p6" "p4 p5 p6"; do
      test=$(for p in $ALL; do [[ " $cal " == *" $p "* ]] || echo -n "$p "; done)
      "$BENCH" evaluate --cal $cal --test $test > "splits/evaluate_${cal// /_}.json"
    done ;;
  timing)  # K = 20 render of a 400×400 view (one repeat: minutes on the loaded machine) and the
           # shared-encoding vs generic comparison on a 64×64 view
    "$BENCH" timing p4 --size 400 --K 20 --repeats 1 --threads 2 > timing_400.json; cat timing_400.json
    "$BENCH" timing p4 --size 64 --K 20 --repeats 3 --threads 2 --generic > timing_64.json; cat timing_64.json ;;
  tables) python3 "$ROOT/bench/calibration_tables.py" . ;;
  esac
done
log done
