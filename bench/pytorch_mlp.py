#!/usr/bin/python3
"""PyTorch (CPU) reference for bench/train_bench.cc: the paper's NeRF MLP (the fine network of
the `paper` preset, core/field NerfMlpField) forward + backward + Adam on one batch.

Architecture, as in core/field/dual_head_field.h: frequency encoding L=10 of the position
(3 + 3*2*10 = 63 inputs), trunk 8x256 ReLU with the input concatenated into hidden layer 5 (NeRF's
skips=[4]), dropout p=0.1 after every hidden layer, trunk output = raw sigma, raw beta and 256
features; colour MLP [256 features, direction encoding L=4 (27)] -> 128 -> 3 (sigmoid).
Loss: MSE of the colour + mean(softplus(sigma) * beta) so every output gets a gradient.

Needs Debian's python3-torch (apt-get install python3-torch); it is not in scripts/setup-deps
because it is large and only this benchmark uses it.

Usage: python3 bench/pytorch_mlp.py [--batch 4096] [--steps 10] [--threads 1,2] [--json]
"""
import argparse
import json
import sys
import time

try:
    import torch
    import torch.nn as nn
except ImportError:
    print(json.dumps({"error": "python3-torch is not installed (apt-get install python3-torch)"}))
    sys.exit(0)


def encode(x, bands):
    out = [x]
    for k in range(bands):
        out.append(torch.sin((2.0 ** k) * torch.pi * x))
        out.append(torch.cos((2.0 ** k) * torch.pi * x))
    return torch.cat(out, dim=-1)


class PaperMlp(nn.Module):
    def __init__(self, width=256, depth=8, skip=5, p=0.1):
        super().__init__()
        self.skip = skip
        in_dim = 63
        layers = []
        for i in range(depth):
            d_in = in_dim if i == 0 else width
            if i == skip:
                d_in = width + in_dim
            layers.append(nn.Linear(d_in, width))
        self.layers = nn.ModuleList(layers)
        self.heads = nn.Linear(width, 2 + 256)
        self.color = nn.Sequential(nn.Linear(256 + 27, 128), nn.ReLU(), nn.Dropout(p), nn.Linear(128, 3))
        self.drop = nn.Dropout(p)

    def forward(self, x_enc, d_enc):
        h = x_enc
        for i, layer in enumerate(self.layers):
            if i == self.skip:
                h = torch.cat([h, x_enc], dim=-1)
            h = self.drop(torch.relu(layer(h)))
        out = self.heads(h)
        sigma = nn.functional.softplus(out[:, 0])
        beta = 1e-3 + nn.functional.softplus(out[:, 1])
        rgb = torch.sigmoid(self.color(torch.cat([out[:, 2:], d_enc], dim=-1)))
        return sigma, beta, rgb


def measure(batch, steps, threads):
    torch.set_num_threads(threads)
    torch.manual_seed(0)
    model = PaperMlp()
    model.train()
    opt = torch.optim.Adam(model.parameters(), lr=5e-4)
    x = torch.rand(batch, 3) * 2 - 1
    d = nn.functional.normalize(torch.randn(batch, 3), dim=-1)
    target = torch.rand(batch, 3)
    x_enc, d_enc = encode(x, 10), encode(d, 4)
    times, cpu = [], []
    for step in range(steps + 2):
        t0 = time.perf_counter()
        c0 = time.process_time()
        opt.zero_grad()
        sigma, beta, rgb = model(x_enc, d_enc)
        loss = ((rgb - target) ** 2).mean() + (sigma * beta).mean()
        loss.backward()
        opt.step()
        if step >= 2:  # the first steps warm up allocators
            times.append(time.perf_counter() - t0)
            cpu.append((time.process_time() - c0) / threads)
    times.sort()
    cpu.sort()
    median = times[len(times) // 2]
    return {"threads": threads, "batch": batch, "median_step_s": median,
            "samples_per_second": batch / median,
            # process CPU time / threads: what the cores deliver on an idle machine
            "cpu_samples_per_second": batch / cpu[len(cpu) // 2]}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--batch", type=int, default=4096)
    ap.add_argument("--steps", type=int, default=10)
    ap.add_argument("--threads", default="1,2")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args()
    results = [measure(a.batch, a.steps, int(t)) for t in a.threads.split(",")]
    report = {"torch": torch.__version__, "results": results}
    if a.json:
        print(json.dumps(report))
    else:
        for r in results:
            print(f"pytorch {torch.__version__} paper MLP fwd+bwd+Adam batch {r['batch']} "
                  f"threads {r['threads']}: {r['samples_per_second']:.0f} samples/s "
                  f"({r['median_step_s'] * 1e3:.1f} ms/step), {r['cpu_samples_per_second']:.0f} at CPU/threads")


if __name__ == "__main__":
    main()
