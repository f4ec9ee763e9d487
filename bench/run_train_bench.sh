#!/usr/bin/env bash
# Runs bench_train (ours) and bench/pytorch_mlp.py (PyTorch CPU, the paper's MLP on the same
# 4096-sample batch) one after the other and prints the ratios that docs/performance.md quotes.
# Usage: bench/run_train_bench.sh [build-dir] [--quick]
set -euo pipefail
here="$(cd "$(dirname "$0")" && pwd)"
build="${1:-$here/../build}"
quick="${2:-}"
bin="$build/bin/bench_train"
[[ -x "$bin" ]] || { echo "missing $bin: build the bench_train target first" >&2; exit 1; }
ours="$("$bin" --json $quick)"
if [[ "$quick" == "--quick" ]]; then steps=4; else steps=10; fi
py="${PYTHON:-/usr/bin/python3}"
torch="$("$py" "$here/pytorch_mlp.py" --json --steps "$steps" --threads 1,2)"
python3 - "$ours" "$torch" <<'PY'
import json, sys
ours, torch = json.loads(sys.argv[1]), json.loads(sys.argv[2])
for t in (1, 2):
    print(f"threads {t}: GEMM peak {ours[f'gemm_gflops_4096x256x256_t{t}']:.1f} GFLOP/s (4096x256x256), "
          f"{ours[f'gemm_gflops_4096x64x64_t{t}']:.1f} (4096x64x64)")
    print(f"  fast field step (2^16 samples, fwd+bwd+Adam): {ours[f'fast_field_step_samples_per_s_t{t}']/1e6:.3f} M samples/s wall, "
          f"{ours[f'fast_field_step_cpu_samples_per_s_t{t}']/1e6:.3f} M at CPU/{t}")
    p = ours[f'paper_field_step_samples_per_s_t{t}']
    pc = ours[f'paper_field_step_cpu_samples_per_s_t{t}']
    line = f"  paper MLP step (4096 samples, fwd+bwd+Adam): ours {p:.0f} samples/s wall ({pc:.0f} at CPU/{t})"
    if "results" in torch:
        r = [x for x in torch["results"] if x["threads"] == t][0]
        line += (f", PyTorch {torch['torch']} {r['samples_per_second']:.0f} wall ({r['cpu_samples_per_second']:.0f} at CPU/{t}); "
                 f"ratio ours/PyTorch {p / r['samples_per_second']:.2f}x wall, {pc / r['cpu_samples_per_second']:.2f}x CPU")
    else:
        line += f" (PyTorch: {torch.get('error')})"
    print(line)
print(f"whole training steps, 2 threads: fast {ours['fast_trainer_samples_per_s_t2']/1e6:.3f} M samples/s wall "
      f"({ours['fast_trainer_cpu_samples_per_s_t2']/1e6:.3f} M at CPU/2, {ours['fast_trainer_samples_per_ray']:.1f} samples/ray), "
      f"paper {ours['paper_trainer_samples_per_s_t2']:.0f} samples/s wall ({ours['paper_trainer_cpu_samples_per_s_t2']:.0f} at CPU/2)")
PY
