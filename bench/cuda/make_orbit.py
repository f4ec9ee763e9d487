#!/usr/bin/env python3
"""A larger variant of the built-in tiny-orbit sample for the 200-step CPU/GPU PSNR comparison
(bench/cuda/gpu_check.sh): the same green ball on a checkered floor, rendered by
resources/samples/tiny-orbit/generate.py (pure Python) with more views and pixels.

  python3 bench/cuda/make_orbit.py OUT_DIR [--views 24] [--width 128] [--height 96]
"""
import argparse
import os
import re
import sys

HERE = os.path.dirname(os.path.abspath(__file__))
GENERATOR = os.path.join(HERE, "..", "..", "resources", "samples", "tiny-orbit", "generate.py")


def substitute(pattern, replacement, text):
    out, count = re.subn(pattern, replacement, text, count=1, flags=re.M)
    if count != 1:
        sys.exit(f"make_orbit.py: {GENERATOR} has no line matching {pattern!r}")
    return out


def main():
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    parser.add_argument("out")
    parser.add_argument("--views", type=int, default=24)
    parser.add_argument("--width", type=int, default=128)
    parser.add_argument("--height", type=int, default=96)
    args = parser.parse_args()
    focal = 40.0 * args.width / 48.0  # the sample's field of view
    with open(GENERATOR) as f:
        src = f.read()
    src = substitute(r"^HERE = .*$", f"HERE = {os.path.abspath(args.out)!r}", src)
    src = substitute(r"^W, H, F = .*$", f"W, H, F = {args.width}, {args.height}, {focal}", src)
    src = substitute(r"^N_VIEWS, RADIUS, HEIGHT = \d+", f"N_VIEWS, RADIUS, HEIGHT = {args.views}", src)
    os.makedirs(args.out, exist_ok=True)
    exec(compile(src, GENERATOR, "exec"), {"__name__": "__main__", "__file__": GENERATOR})
    print(f"wrote {args.views} views of {args.width}x{args.height} to {args.out}")


if __name__ == "__main__":
    main()
