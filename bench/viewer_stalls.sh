#!/usr/bin/env bash
# Acceptance 2 of the viewer issue with the machine's own pauses measured beside it: runs
# `bench_hiccup --mode sleep` (SCHED_FIFO sleepers, one per CPU; needs root or CAP_SYS_NICE)
# for the whole of `plantnerf-viewer --bench-train S`, then lines the viewer's frames over 33 ms
# up with the gaps (bench/viewer_stalls.py). docs/performance.md, "Viewer", has the results.
#
#   [VIEWER_ARGS="--train-nice 10"] bench/viewer_stalls.sh BUILD_DIR PROJECT [SECONDS=60] [OUT_DIR=/tmp/viewer_stalls]
set -euo pipefail
build=${1:?usage: viewer_stalls.sh BUILD_DIR PROJECT [SECONDS] [OUT_DIR]}
project=${2:?usage: viewer_stalls.sh BUILD_DIR PROJECT [SECONDS] [OUT_DIR]}
seconds=${3:-60}
out=${4:-/tmp/viewer_stalls}
here=$(cd "$(dirname "$0")" && pwd)
mkdir -p "$out"
# Long enough for both halves (alone, then with the viewer) plus loading and the held-out eval.
"$build/bin/bench_hiccup" --mode sleep --seconds $((2 * seconds + 40)) --threshold-ms 0.5 \
  --log "$out/hiccups.csv" >"$out/hiccups.txt" &
hiccup=$!
"$build/bin/plantnerf-viewer" --headless --project "$project" --show preview --snap 8 \
  --bench-train "$seconds" --fps 30 --frame-log "$out/frames.csv" ${VIEWER_ARGS:-} | tee "$out/viewer.txt"
wait "$hiccup"
cat "$out/hiccups.txt"
python3 "$here/viewer_stalls.py" "$out/frames.csv" "$out/hiccups.csv" | tee "$out/stalls.md"
