#!/usr/bin/env python3
"""manifest.json of the protocol benchmark (bench/make_protocol_benchmark.sh) in the benchmark
format of core/eval (core/eval/protocol.h): every finished project <base>_<config> (maps/residuals.bin
present) with the fields the tables group by: base_plant, n_frames, selection, preset, variant,
species (from synth/manifest.json). Usage: protocol_manifest.py W ITERS. Written atomically."""
import json
import os
import sys

# configuration → (n_frames, selection, preset, variant)
CONFIGS = {
    "ref": (30, "visar", "fast", "full"),
    "n15": (15, "visar", "fast", "full"),
    "n50": (50, "visar", "fast", "full"),
    "uniform": (30, "uniform", "fast", "full"),
    "balanced": (30, "visar", "balanced", "full"),
    "no_dropout": (30, "visar", "fast", "no_dropout"),
    "mse": (30, "visar", "fast", "mse"),
    "no_anneal": (30, "visar", "fast", "no_anneal"),
    "no_distortion": (30, "visar", "fast", "no_distortion"),
}


def main(w, iters):
    synth = json.load(open(os.path.join(w, "synth", "manifest.json")))
    bases = {}
    for p in synth["plants"]:  # plant_007 → p07
        bases["p" + p["name"][-2:]] = p
    plants, missing = [], []
    for config, (n, selection, preset, variant) in CONFIGS.items():
        for base in sorted(bases):
            name = f"{base}_{config}"
            if not os.path.isfile(os.path.join(w, name, "maps", "residuals.bin")):
                missing.append(name)
                continue
            s = bases[base]
            plants.append({"name": name, "input": name, "role": s["role"], "species": s["species"],
                           "seed": s["seed"], "base_plant": base, "config": config, "n_frames": n,
                           "selection": selection, "preset": preset, "variant": variant,
                           "preset_file": f"presets/protocol_{variant if variant != 'full' else preset}.json",
                           "gt_mesh": f"synth/{s['name']}/gt_mesh.ply"})
    m = {"name": "protocol10",
         "note": "10 base plants x configurations (N, selection, preset, training ablation), "
                 "made by bench/make_protocol_benchmark.sh; reference: N = 30, visar, fast, full",
         "defaults": {"width": 128, "height": 128, "video_frames": 120, "iters": iters,
                      "holdout_every": 8, "background": [1, 1, 1], "K": 20},
         "reference": {"n_frames": 30, "selection": "visar", "preset": "fast", "variant": "full"},
         "missing": missing, "plants": plants}
    tmp = os.path.join(w, "manifest.json.tmp")
    with open(tmp, "w") as f:
        json.dump(m, f, indent=1)
    os.replace(tmp, os.path.join(w, "manifest.json"))
    print(f"manifest.json: {len(plants)} projects, {len(missing)} not finished")


if __name__ == "__main__":
    main(sys.argv[1], int(sys.argv[2]))
