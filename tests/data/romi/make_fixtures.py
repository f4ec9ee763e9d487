#!/usr/bin/env python3
"""Writes the made-up ROMI scans under tests/data/romi/ (python3 standard library only).

Four cameras on a circle of radius 300 mm around (375, 375) at z = 80, looking at the centre,
OPENCV 8x6 with fx = fy = 7; each image is an 8x6 PNG gradient. Layouts:
  plantdb/               2021 on: <id>_rgb.json with "channel", approximate_pose in degrees
  imager-2019/           2019-2020: <id>.json, no channel, pose in radians, colmap_camera
  imager-2019-pan-degrees/  malformed: the 2019-2020 layout with pan in degrees
  imager-2019-no-camera/    malformed: 00002.json has no colmap_camera block
  mixed-layouts/            malformed: plantdb files and a 2019-2020 file in one scan
Run from this folder: python3 make_fixtures.py
"""
import json
import math
import os
import shutil
import struct
import zlib

W, H = 8, 6
CENTRE = (375.0, 375.0, 80.0)
RADIUS = 300.0
N = 4


def png(path, seed):
    rows = b""
    for y in range(H):
        rows += b"\x00" + bytes(
            v for x in range(W) for v in ((x * 30 + seed * 40) % 256, y * 40, 128))
    def chunk(kind, data):
        return (struct.pack(">I", len(data)) + kind + data +
                struct.pack(">I", zlib.crc32(kind + data) & 0xFFFFFFFF))
    data = (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", W, H, 8, 2, 0, 0, 0)) +
            chunk(b"IDAT", zlib.compress(rows, 9)) + chunk(b"IEND", b""))
    with open(path, "wb") as f:
        f.write(data)


def cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def camera(i):
    theta = 2 * math.pi * i / N + math.pi  # view 0 at x = 75, as the real scan
    p = (CENTRE[0] + RADIUS * math.cos(theta), CENTRE[1] + RADIUS * math.sin(theta), CENTRE[2])
    f = tuple((c - q) / RADIUS for c, q in zip(CENTRE, p))
    down = (0.0, 0.0, -1.0)
    right = cross(down, f)
    rot = [list(right), list(down), list(f)]
    tvec = [-sum(rot[r][k] * p[k] for k in range(3)) for r in range(3)]
    rot = [[round(v, 12) + 0.0 for v in row] for row in rot]
    tvec = [round(v, 9) + 0.0 for v in tvec]
    pan_deg = (math.degrees(theta) + 90.0) % 360.0
    return p, pan_deg, {
        "camera_model": {"id": 1, "model": "OPENCV", "width": W, "height": H,
                         "params": [7.0, 7.0, 4.0, 3.0, 0.0, 0.0, 0.0, 0.0]},
        "rotmat": rot, "tvec": tvec}


def write_json(path, obj):
    with open(path, "w") as f:
        json.dump(obj, f, indent=4, sort_keys=True)
        f.write("\n")


def scan(name, layout_of, degrees_2019=False, drop_camera=None):
    root = name
    shutil.rmtree(root, ignore_errors=True)
    os.makedirs(os.path.join(root, "images"))
    os.makedirs(os.path.join(root, "metadata", "images"))
    write_json(os.path.join(root, "metadata", "images.json"),
               {"channels": ["rgb"], "workspace": {"x": [340, 440], "y": [330, 410], "z": [-180, 105]}})
    for i in range(N):
        p, pan_deg, cam = camera(i)
        xyz = [round(p[0], 6), round(p[1], 6), p[2]]
        if layout_of(i) == "plantdb":
            ident = "%05d_rgb" % i
            meta = {"approximate_pose": xyz + [pan_deg, 0], "channel": "rgb",
                    "colmap_camera": cam, "shot_id": "%06d" % i}
        else:
            ident = "%05d" % i
            pan = pan_deg if degrees_2019 else math.radians(pan_deg)
            meta = {"pose": xyz + [pan, 0.0], "colmap_camera": cam}
        if drop_camera == i:
            del meta["colmap_camera"]
        write_json(os.path.join(root, "metadata", "images", ident + ".json"), meta)
        png(os.path.join(root, "images", ident + ".png"), i)


scan("plantdb", lambda i: "plantdb")
with open(os.path.join("plantdb", "scan.toml"), "w") as f:
    f.write('[ScanPath]\nclass_name = "Circle"\n\n[Scan.scanner.cnc]\nmodule = "plantimager.grbl"\n')
scan("imager-2019", lambda i: "2019")
scan("imager-2019-pan-degrees", lambda i: "2019", degrees_2019=True)
scan("imager-2019-no-camera", lambda i: "2019", drop_camera=2)
scan("mixed-layouts", lambda i: "plantdb" if i < 2 else "2019")
