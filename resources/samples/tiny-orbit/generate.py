#!/usr/bin/env python3
"""Generates the tiny built-in sample: 4 views (48x36 PNG) of a green ball on a checkered floor,
from cameras on a circle of radius 2 m, 1 m above the floor, all looking at the ball, plus the
instant-ngp style transforms.json (world_from_cam, OpenGL camera axes). Pure Python (no numpy).
Run from anywhere: python3 generate.py  (writes next to this file)."""
import json, math, os, struct, zlib

HERE = os.path.dirname(os.path.abspath(__file__))
W, H, F = 48, 36, 40.0
CX, CY = W / 2, H / 2
TARGET = (0.0, 0.0, 0.3)
BALL_C, BALL_R = (0.0, 0.0, 0.3), 0.3
N_VIEWS, RADIUS, HEIGHT = 4, 2.0, 1.0


def sub(a, b): return tuple(x - y for x, y in zip(a, b))
def add(a, b): return tuple(x + y for x, y in zip(a, b))
def mul(a, s): return tuple(x * s for x in a)
def dot(a, b): return sum(x * y for x, y in zip(a, b))
def cross(a, b): return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])
def norm(a): return mul(a, 1.0 / math.sqrt(dot(a, a)))


def shade(o, d):
    light = norm((0.4, -0.3, 1.0))
    # ball
    oc = sub(o, BALL_C)
    b = dot(oc, d)
    c = dot(oc, oc) - BALL_R ** 2
    disc = b * b - c
    if disc > 0:
        t = -b - math.sqrt(disc)
        if t > 0:
            n = norm(sub(add(o, mul(d, t)), BALL_C))
            k = 0.25 + 0.75 * max(0.0, dot(n, light))
            return (0.15 * k, 0.75 * k, 0.2 * k)
    # floor z = 0
    if d[2] < 0:
        t = -o[2] / d[2]
        p = add(o, mul(d, t))
        check = (math.floor(p[0] * 4) + math.floor(p[1] * 4)) % 2
        v = 0.8 if check else 0.45
        return (v, v * 0.9, v * 0.75)
    return (0.6, 0.75, 0.95)  # sky


def write_png(path, rows):
    raw = b"".join(b"\x00" + bytes(r) for r in rows)
    def chunk(tag, data):
        return struct.pack(">I", len(data)) + tag + data + struct.pack(">I", zlib.crc32(tag + data) & 0xFFFFFFFF)
    png = b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0))
    png += chunk(b"IDAT", zlib.compress(raw, 9)) + chunk(b"IEND", b"")
    with open(path, "wb") as f:
        f.write(png)


frames = []
os.makedirs(os.path.join(HERE, "images"), exist_ok=True)
for i in range(N_VIEWS):
    a = 2 * math.pi * i / N_VIEWS + 0.3
    centre = (RADIUS * math.cos(a), RADIUS * math.sin(a), HEIGHT)
    fwd = norm(sub(TARGET, centre))
    right = norm(cross(fwd, (0, 0, 1)))
    down = cross(fwd, right)
    rows = []
    for v in range(H):
        row = []
        for u in range(W):
            x, y = (u + 0.5 - CX) / F, (v + 0.5 - CY) / F  # pixel centres (corner convention)
            d = norm(add(add(mul(right, x), mul(down, y)), fwd))
            row += [min(255, int(round(255 * c))) for c in shade(centre, d)]
        rows.append(row)
    name = f"images/view_{i:02d}.png"
    write_png(os.path.join(HERE, name), rows)
    up, back = mul(down, -1), mul(fwd, -1)  # OpenGL camera axes: x right, y up, z back
    m = [[right[r], up[r], back[r], centre[r]] for r in range(3)] + [[0, 0, 0, 1]]
    frames.append({"file_path": name, "transform_matrix": [[round(x, 12) for x in r] for r in m]})

meta = {"camera_model": "PINHOLE", "w": W, "h": H, "fl_x": F, "fl_y": F, "cx": CX, "cy": CY,
        "camera_angle_x": 2 * math.atan(W / (2 * F)), "units": "m", "aabb_scale": 1, "frames": frames}
with open(os.path.join(HERE, "transforms.json"), "w") as f:
    json.dump(meta, f, indent=2)
    f.write("\n")
