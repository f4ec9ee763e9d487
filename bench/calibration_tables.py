#!/usr/bin/env python3
"""Markdown tables for docs/results.md from the outputs of bench/make_benchmark.sh.

  bench/calibration_tables.py <work dir (default /work/bench)>

Reads <W>/plants/manifest.json, <W>/plants/<plant>/{model/train_summary.json, maps/residuals.bin},
and the `plantnerf coverage -o` JSON files under <W>/results/ (evaluate6_K*.json, evaluate12_roles.json,
folds/, splits/, evaluate4_p*.json) and the K / p sweep folders <W>/sweepk, <W>/psweep."""
import array, glob, json, math, os, statistics, struct, sys

W = sys.argv[1] if len(sys.argv) > 1 else "/work/bench"
P, R = os.path.join(W, "plants"), os.path.join(W, "results")
CAL6, TEST6 = ["plant_000", "plant_001", "plant_002"], ["plant_003", "plant_004", "plant_005"]
PS_CAL, PS_TEST = ["plant_000", "plant_001"], ["plant_003", "plant_004"]
ALPHAS = [0.05, 0.10, 0.15, 0.20]
METHODS = ["mc_dropout", "conformal", "uncalibrated_aleatoric", "conformal_aleatoric",
           "uncalibrated_epistemic", "conformal_epistemic", "conformal_plant"]
LABEL = {"mc_dropout": "MC-Dropout, uncalibrated (Gaussian, U_total)",
         "conformal": "**conformal (ours, ray-level, U_total)**",
         "uncalibrated_aleatoric": "aleatoric only, uncalibrated",
         "conformal_aleatoric": "aleatoric only, conformal",
         "uncalibrated_epistemic": "epistemic only, uncalibrated",
         "conformal_epistemic": "epistemic only, conformal",
         "conformal_plant": "plant-level risk control (U_total)"}
SHORT = {n: n.replace("plant_0", "p") for n in [f"plant_{i:03d}" for i in range(12)]}


def load(path):
    return json.load(open(path)) if os.path.exists(path) else None


def method(ev, name):
    return next((m for m in ev["methods"] if m["method"] == name), None)


def at(m, alpha):
    return next(r for r in m["at_alpha"] if abs(r["alpha"] - alpha) < 1e-9)


def pct(x):
    return "∞" if x == "inf" else f"{100 * x:.1f}"


def num(x, f="{:.3f}"):
    return "∞" if x == "inf" or (isinstance(x, float) and math.isinf(x)) else f.format(x)


def residual_stats(path, eps=1e-6):
    """PSNR of the K-pass mean colour, mean U_al / U_ep and median score of a residual file."""
    with open(path, "rb") as f:
        magic, version, per, n = struct.unpack("<8sIIQ", f.read(24))
        a = array.array("f")
        a.frombytes(f.read())
    assert magic == b"PNRESID1" and per == 8 and len(a) == 8 * n, path
    sq = al = ep = 0.0
    scores = []
    for i in range(n):
        o = 8 * i
        e2 = sum((a[o + c] - a[o + 3 + c]) ** 2 for c in range(3))
        sq += e2
        al += a[o + 6]
        ep += a[o + 7]
        scores.append(math.sqrt(e2) / math.sqrt(a[o + 6] + a[o + 7] + eps))
    scores.sort()
    mse = sq / (3 * n)
    return {"rays": n, "psnr": -10 * math.log10(mse), "u_al": al / n, "u_ep": ep / n,
            "score_q50": scores[n // 2], "score_q90": scores[int(0.9 * n)],
            "q": {a: scores[min(n - 1, int((1 - a) * n))] for a in ALPHAS}}


def render_seconds(log):
    """The K-pass render time that `plantnerf uncertainty` prints ("…(shared-encoding path), 14.2 s; …")."""
    if not os.path.exists(log):
        return float("nan")
    for line in open(log):
        if "shared-encoding path" in line or "generic path" in line:
            return float(line.split("),")[1].split(" s")[0])
    return float("nan")


out = []
manifest = load(os.path.join(P, "manifest.json"))
plants = manifest["plants"] if manifest else []
stats = {}
if plants:
    out.append("**Plants** (K = 20 mean colour ĉ over every pixel of the 4 held-out views; score = "
               "‖ĉ − c‖ / sqrt(U_total + 1e-6)):\n")
    out.append("| plant | species | role | iterations | train wall time, loaded machine (s) | held-out PSNR, trainer (dB) | "
               "held-out PSNR, K = 20 (dB) | rays | mean U_al | mean U_ep | median score | 90 % score |")
    out.append("|---|---|---|---|---|---|---|---|---|---|---|---|")
    for p in plants:
        name = p["name"]
        rb = os.path.join(P, name, "maps", "residuals.bin")
        if not os.path.exists(rb):
            continue
        s = stats[name] = residual_stats(rb)
        t = load(os.path.join(P, name, "model", "train_summary.json")) or {}
        out.append(f"| {name} | {p['species']} | {p['role']}{' (6-subset)' if p.get('subset6') else ''} | "
                   f"{t.get('iterations', '?')} | {t.get('seconds', t.get('wall_seconds', float('nan'))):.0f} | "
                   f"{t.get('heldout_psnr', t.get('final_heldout_psnr', float('nan'))):.2f} | {s['psnr']:.2f} | "
                   f"{s['rays']} | {s['u_al']:.2e} | {s['u_ep']:.2e} | {s['score_q50']:.3f} | {s['score_q90']:.3f} |")
    out.append("")
    if stats:
        out.append("**Per-plant score quantiles** — each plant's own (1−α) quantile of s = ‖ĉ − c‖ / sqrt(U_total + ε) "
                   "over its held-out pixels, i.e. the q̂ that would give that plant exactly 1−α coverage. A common q̂ "
                   "can only be right for every plant if these agree:\n")
        out.append("| plant | species | " + " | ".join(f"q(1−{a:.2f})" for a in ALPHAS) + " |")
        out.append("|---|---|" + "---|" * len(ALPHAS))
        for p in plants:
            if p["name"] in stats:
                out.append(f"| {p['name']} | {p['species']} | " +
                           " | ".join(f"{stats[p['name']]['q'][a]:.3f}" for a in ALPHAS) + " |")
        out.append("")
        out.append("Spread of the per-plant q over the plants: " + "; ".join(
            f"α = {a:.2f}: {min(q):.3f} – {max(q):.3f}, CV {statistics.pstdev(q) / statistics.mean(q):.2f}"
            for a in ALPHAS for q in [[stats[n]["q"][a] for n in stats]]) + ".")
        out.append("")


def table5(ev, test, title):
    out.append(title + "\n")
    out.append("| method | coverage (%) | per-plant coverage " + " / ".join(SHORT[t] for t in test) +
               " (%) | mean width | ECE | AUSE | NLL |")
    out.append("|---|---|---|---|---|---|---|")
    for name in METHODS:
        m = method(ev, name)
        if not m:
            continue
        r = at(m, 0.10)
        pp = " / ".join(pct(r["coverage_per_plant"][t]) for t in test)
        out.append(f"| {LABEL[name]} | {pct(r['coverage_pooled'])} | {pp} | {num(r['mean_width'])} | "
                   f"{m['ece']:.3f} | {m['ause']:.4f} | {num(m['nll'], '{:.2f}')} |")
    out.append("")


def table9(ev, test, title):
    out.append(title + "\n")
    out.append("| α | target (%) | method | pooled (%) | per plant " + " / ".join(SHORT[t] for t in test) +
               " (%) | q | mean width |")
    out.append("|---|---|---|---|---|---|---|")
    for a in ALPHAS:
        for name in METHODS:
            m = method(ev, name)
            if not m:
                continue
            r = at(m, a)
            out.append(f"| {a:.2f} | {100 * (1 - a):.0f} | {name} | {pct(r['coverage_pooled'])} | "
                       + " / ".join(pct(r["coverage_per_plant"][t]) for t in test)
                       + f" | {num(r['scale'])} | {num(r['mean_width'])} |")
    out.append("")


ev6 = load(os.path.join(R, "evaluate6_K20.json"))
if ev6:
    table5(ev6, TEST6, "**Table 5 (ours), 6 plants: plant_000–002 → plant_003–005, α = 0.10** — pooled over "
           "the 3 test plants' 307 200 held-out rays; ECE over 0.01…0.99; AUSE of the method's uncertainty "
           "(RMSE sparsification); Gaussian NLL per ray:")
    table9(ev6, TEST6, "**Table 9 (ours), 6 plants** — coverage and width at each α:")

roles = load(os.path.join(R, "evaluate12_roles.json"))
if roles:
    test12 = [p["name"] for p in plants if p["role"] == "test"]
    table5(roles, test12, "**Table 5 (ours), 12 plants by the manifest roles: 6 calibration → 6 test, α = 0.10**:")

folds = [load(f) for f in sorted(glob.glob(os.path.join(R, "folds", "evaluate_fold*.json")))]
if folds:
    out.append(f"**12 plants, {len(folds)} plant-wise folds** (fold f: test plants 3f…3f+2, one per species; "
               "calibration on the other 9). Every plant is a test plant once; pooled = mean over the 12 test "
               "plants (equal ray counts); per-plant min – max; ECE / AUSE / NLL are means over the folds:\n")
    out.append("| method | α | target (%) | pooled (%) | min – max per plant (%) | std over plants (points) | "
               "mean width | ECE | AUSE | NLL |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    for name in METHODS:
        ms = [method(f, name) for f in folds]
        for a in ALPHAS:
            per = [v for m in ms for v in at(m, a)["coverage_per_plant"].values()]
            widths = [at(m, a)["mean_width"] for m in ms]
            w = "∞" if "inf" in widths else f"{statistics.mean(widths):.3f}"
            out.append(f"| {name} | {a:.2f} | {100 * (1 - a):.0f} | {100 * statistics.mean(per):.1f} | "
                       f"{100 * min(per):.1f} – {100 * max(per):.1f} | {100 * statistics.pstdev(per):.1f} | {w} | "
                       f"{statistics.mean(m['ece'] for m in ms):.3f} | {statistics.mean(m['ause'] for m in ms):.4f} | "
                       f"{num(statistics.mean(m['nll'] for m in ms), '{:.2f}')} |")
    out.append("")
    out.append("Per-plant coverage of the conformal interval in its fold (%):\n")
    names = [t for f in folds for t in at(method(f, "conformal"), 0.1)["coverage_per_plant"]]
    out.append("| α | " + " | ".join(SHORT[n] for n in names) + " |")
    out.append("|---|" + "---|" * len(names))
    for a in ALPHAS:
        vals = {}
        for f in folds:
            vals.update(at(method(f, "conformal"), a)["coverage_per_plant"])
        out.append(f"| {a:.2f} | " + " | ".join(pct(vals[n]) for n in names) + " |")
    out.append("")

splits = sorted(glob.glob(os.path.join(R, "splits", "evaluate_*.json")))
if splits:
    acc = {}
    for f in splits:
        e = json.load(open(f))
        for name in ["conformal", "mc_dropout", "conformal_aleatoric", "conformal_epistemic"]:
            for r in method(e, name)["at_alpha"]:
                acc.setdefault((name, r["alpha"]), []).append(r)
    out.append(f"**All {len(splits)} splits of the 6 plants into 3 calibration + 3 test plants** (the marginal "
               "guarantee is an average over draws of plants):\n")
    out.append("| method | α | target (%) | mean pooled over splits (%) | std over splits (points) | "
               "min – max over splits (%) | worst / best single test plant (%) |")
    out.append("|---|---|---|---|---|---|---|")
    for (name, a), rs in sorted(acc.items()):
        pooled = [r["coverage_pooled"] for r in rs]
        worst = min(min(r["coverage_per_plant"].values()) for r in rs)
        best = max(max(r["coverage_per_plant"].values()) for r in rs)
        out.append(f"| {name} | {a:.2f} | {100 * (1 - a):.0f} | {100 * statistics.mean(pooled):.1f} | "
                   f"{100 * statistics.pstdev(pooled):.1f} | {100 * min(pooled):.1f} – {100 * max(pooled):.1f} | "
                   f"{100 * worst:.1f} / {100 * best:.1f} |")
    out.append("")

rows = []
for k in [5, 10, 20, 50]:
    e = load(os.path.join(R, f"evaluate6_K{k}.json"))
    if not e:
        continue
    base = P if k == 20 else os.path.join(W, "sweepk", f"K{k}")
    files = [os.path.join(base, q, "maps", "residuals.bin") for q in CAL6 + TEST6]
    sec = f"{sum(render_seconds(os.path.join(base, q, 'uncertainty.log')) for q in CAL6 + TEST6):.0f} s"
    ss = [residual_stats(f) for f in files if os.path.exists(f)]
    c, u = method(e, "conformal"), method(e, "mc_dropout")
    rows.append(f"| 0.10 (6 plants) | {k} | {statistics.mean(x['psnr'] for x in ss):.2f} | "
                f"{statistics.mean(x['u_ep'] for x in ss):.2e} | {pct(at(c, 0.1)['coverage_pooled'])} | "
                f"{c['ece']:.3f} | {c['ause']:.4f} | {pct(at(u, 0.1)['coverage_pooled'])} | {u['ece']:.3f} | {sec} |")
psp = os.path.join(R, "psweep_plants.txt")  # "p sweep plants: calibration a b , test c d" (make_benchmark.sh)
if os.path.exists(psp):
    line = open(psp).read().split(":", 1)[1]
    PS_CAL = line.split("calibration")[1].split(",")[0].split()
    PS_TEST = line.split("test")[1].split()
for p in ["0.05", "0.1", "0.2"]:
    e = load(os.path.join(R, f"evaluate4_p{p}.json"))
    if not e:
        continue
    base = P if p == "0.1" else os.path.join(W, "psweep", f"p{p}")
    ss = [residual_stats(os.path.join(base, q, "maps", "residuals.bin")) for q in PS_CAL + PS_TEST]
    c, u = method(e, "conformal"), method(e, "mc_dropout")
    who = ", ".join(SHORT[q] for q in PS_CAL) + " → " + ", ".join(SHORT[q] for q in PS_TEST)
    rows.append(f"| {p} ({who}) | 20 | {statistics.mean(x['psnr'] for x in ss):.2f} | "
                f"{statistics.mean(x['u_ep'] for x in ss):.2e} | {pct(at(c, 0.1)['coverage_pooled'])} | "
                f"{c['ece']:.3f} | {c['ause']:.4f} | {pct(at(u, 0.1)['coverage_pooled'])} | {u['ece']:.3f} | |")
if rows:
    out.append("**Table 8 (ours)** — K and p sweep at α = 0.10 (PSNR of the K-pass mean colour and mean U_ep over "
               "the held-out pixels of the plants involved; time = render wall time printed by `plantnerf uncertainty`, summed over "
               "the 6 plants' 4 held-out views each, K-pass render only, 1 thread, loaded machine):\n")
    out.append("| p | K | PSNR (dB) | mean U_ep | conformal coverage (%) | conformal ECE | conformal AUSE | "
               "MC-Dropout coverage (%) | MC-Dropout ECE | time |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    out += rows
print("\n".join(out))
