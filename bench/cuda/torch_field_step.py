#!/usr/bin/env python3
"""The fast field's training step in plain PyTorch on the same GPU, as a yardstick for
bench_cuda_field_step (docs/cuda.md). Same architecture and the same step:

  hash grid (16 levels x 2 features, 2^19 rows per hashed level, resolution 16..1024, dense
  levels where they fit, the same spatial hash) -> trunk 32-64-16 (ReLU, dropout 0.1) ->
  trunc_exp density, [16 trunk outputs, SH degree 4 of the direction] -> colour MLP 32-64-64-3
  (dropout 0.1) -> sigmoid -> compositing of fixed-length rays -> backward of a fixed colour
  gradient -> Adam (beta 0.9/0.99, eps 1e-15) over every parameter -> zero-grad.

Eager PyTorch (autograd, float32, no custom kernels). Prints the median step in samples/s and,
with --json, one line of JSON. Nothing is downloaded.

  python3 bench/cuda/torch_field_step.py [--rays 4096] [--samples-per-ray 64] [--reps 20] [--json]
"""
import argparse
import json
import math
import statistics
import sys
import time

try:
    import torch
except ImportError:  # the GPU machine has PyTorch; say so clearly elsewhere
    print("torch_field_step: PyTorch is not installed", file=sys.stderr)
    sys.exit(2)


class HashGrid(torch.nn.Module):
    """Multiresolution hash encoding with the layout of core/field/encoding.cc."""

    def __init__(self, levels=16, features=2, log2_size=19, base=16, finest=1024):
        super().__init__()
        b = math.exp((math.log(finest) - math.log(base)) / (levels - 1))
        size_t = 1 << log2_size
        res, offsets, dense, sizes = [], [], [], []
        offset = 0
        for level in range(levels):
            r = int(math.floor(base * b**level + 1e-6))
            verts = (r + 1) ** 3
            is_dense = verts <= size_t
            size = verts if is_dense else size_t
            res.append(r)
            offsets.append(offset)
            dense.append(is_dense)
            sizes.append(size)
            offset += (size + 63) // 64 * 64
        self.levels, self.features = levels, features
        self.register_buffer("res", torch.tensor(res, dtype=torch.int64))
        self.register_buffer("offsets", torch.tensor(offsets, dtype=torch.int64))
        self.register_buffer("dense", torch.tensor(dense))
        self.register_buffer("sizes", torch.tensor(sizes, dtype=torch.int64))
        self.table = torch.nn.Parameter((torch.rand(offset, features) * 2 - 1) * 1e-4)
        corners = torch.tensor([[c & 1, (c >> 1) & 1, (c >> 2) & 1] for c in range(8)])
        self.register_buffer("corners", corners)

    def forward(self, x):  # x: (n, 3) in [0, 1]
        x = x.clamp(0.0, 1.0)
        res = self.res.view(-1, 1, 1).to(x.dtype)
        p = x.unsqueeze(0) * res  # (L, n, 3)
        cell = torch.minimum(p.floor(), res - 1)
        frac = p - cell
        cell = cell.to(torch.int64).unsqueeze(2) + self.corners.view(1, 1, 8, 3)  # (L, n, 8, 3)
        ix, iy, iz = cell[..., 0], cell[..., 1], cell[..., 2]
        stride = (self.res + 1).view(-1, 1, 1)
        dense_index = ix + stride * (iy + stride * iz)
        hashed = (ix ^ (iy * 2654435761) ^ (iz * 805459861)) & (self.sizes.view(-1, 1, 1) - 1)
        index = torch.where(self.dense.view(-1, 1, 1), dense_index, hashed)
        index = index + self.offsets.view(-1, 1, 1)
        c = self.corners.view(1, 1, 8, 3).to(x.dtype)
        f = frac.unsqueeze(2)
        weight = (c * f + (1 - c) * (1 - f)).prod(-1)  # (L, n, 8)
        feats = self.table[index]  # (L, n, 8, F)
        enc = (weight.unsqueeze(-1) * feats).sum(2)  # (L, n, F)
        return enc.permute(1, 0, 2).reshape(x.shape[0], -1)


def spherical_harmonics16(d):
    x, y, z = d[:, 0], d[:, 1], d[:, 2]
    xy, xz, yz, x2, y2, z2 = x * y, x * z, y * z, x * x, y * y, z * z
    return torch.stack([
        torch.full_like(x, 0.28209479177387814), -0.48860251190291987 * y,
        0.48860251190291987 * z, -0.48860251190291987 * x, 1.0925484305920792 * xy,
        -1.0925484305920792 * yz, 0.94617469575755997 * z2 - 0.31539156525251999,
        -1.0925484305920792 * xz, 0.54627421529603959 * x2 - 0.54627421529603959 * y2,
        0.59004358992664352 * y * (-3.0 * x2 + y2), 2.8906114426405538 * xy * z,
        0.45704579946446572 * y * (1.0 - 5.0 * z2), 0.3731763325901154 * z * (5.0 * z2 - 3.0),
        0.45704579946446572 * x * (1.0 - 5.0 * z2), 1.4453057213202769 * z * (x2 - y2),
        0.59004358992664352 * x * (-x2 + 3.0 * y2)], dim=1)


class Field(torch.nn.Module):
    def __init__(self, dropout=0.1):
        super().__init__()
        self.grid = HashGrid()
        self.trunk = torch.nn.Sequential(torch.nn.Linear(32, 64), torch.nn.ReLU(),
                                         torch.nn.Dropout(dropout), torch.nn.Linear(64, 16))
        self.color = torch.nn.Sequential(torch.nn.Linear(32, 64), torch.nn.ReLU(),
                                         torch.nn.Dropout(dropout), torch.nn.Linear(64, 64),
                                         torch.nn.ReLU(), torch.nn.Dropout(dropout),
                                         torch.nn.Linear(64, 3))

    def forward(self, x, d):
        raw = self.trunk(self.grid(x))
        sigma = torch.exp(raw[:, 0].clamp(max=15.0))
        rgb = torch.sigmoid(self.color(torch.cat([raw, spherical_harmonics16(d)], dim=1)))
        return sigma, rgb


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("--rays", type=int, default=4096)
    parser.add_argument("--samples-per-ray", type=int, default=64)
    parser.add_argument("--reps", type=int, default=20)
    parser.add_argument("--json", action="store_true")
    args = parser.parse_args()
    if not torch.cuda.is_available():
        print("torch_field_step: no CUDA device visible to PyTorch", file=sys.stderr)
        return 2
    dev = torch.device("cuda")
    torch.manual_seed(1)
    rays, per_ray = args.rays, args.samples_per_ray
    n = rays * per_ray
    field = Field().to(dev).train()
    opt = torch.optim.Adam(field.parameters(), lr=1e-2, betas=(0.9, 0.99), eps=1e-15)
    origin = torch.rand(rays, 1, 3, device=dev)
    direction = torch.nn.functional.normalize(torch.rand(rays, 1, 3, device=dev) * 2 - 1, dim=-1)
    t = (torch.arange(per_ray, device=dev) / per_ray - 0.5).view(1, -1, 1)
    pos = (origin + t * direction).reshape(n, 3)
    dirs = direction.expand(rays, per_ray, 3).reshape(n, 3).contiguous()
    dt = torch.full((rays, per_ray), 1.0 / per_ray, device=dev)
    d_color = (torch.rand(rays, 3, device=dev) * 2 - 1) / rays
    background = torch.ones(3, device=dev)

    def step():
        opt.zero_grad(set_to_none=True)
        sigma, rgb = field(pos, dirs)
        tau = sigma.view(rays, per_ray) * dt
        alpha = 1 - torch.exp(-tau)
        trans = torch.exp(-(torch.cumsum(tau, dim=1) - tau))
        w = trans * alpha
        color = (w.unsqueeze(-1) * rgb.view(rays, per_ray, 3)).sum(1)
        color = color + (1 - w.sum(1, keepdim=True)) * background
        (color * d_color).sum().backward()
        opt.step()

    for _ in range(3):
        step()
    torch.cuda.synchronize()
    ms = []
    for _ in range(args.reps):
        t0 = time.perf_counter()
        step()
        torch.cuda.synchronize()
        ms.append((time.perf_counter() - t0) * 1e3)
    median = statistics.median(ms)
    rate = n / (median * 1e-3)
    name = torch.cuda.get_device_name(0)
    if args.json:
        print(json.dumps({"bench": "torch_field_step", "device": name, "torch": torch.__version__,
                          "rays": rays, "samples_per_ray": per_ray, "samples": n,
                          "median_ms": median, "min_ms": min(ms), "samples_per_s": rate}))
    else:
        print(f"PyTorch {torch.__version__} fast step on {name}: {n} samples ({rays} rays x "
              f"{per_ray}), median {median:.3f} ms (min {min(ms):.3f}) over {args.reps} steps: "
              f"{rate * 1e-6:.2f} M samples/s")
    return 0


if __name__ == "__main__":
    sys.exit(main())
