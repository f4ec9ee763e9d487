#!/usr/bin/env python3
"""Markdown tables for docs/results.md from the outputs of bench/calibration_benchmark.sh.

  bench/calibration_tables.py <work dir>

Reads evaluate_K*.json / evaluate_p*.json (bench_uncertainty evaluate), <plant>/maps*/residuals.json
and <plant>/model*/train_summary.json."""
import json, os, sys, glob

W = sys.argv[1]
CAL, TEST = ["p1", "p2", "p3"], ["p4", "p5", "p6"]


def load(name):
    p = os.path.join(W, name)
    return json.load(open(p)) if os.path.exists(p) else None


def method(ev, name):
    for m in ev["methods"]:
        if m["method"] == name:
            return m
    return None


def row_at(m, alpha):
    for r in m["at_alpha"]:
        if abs(r["alpha"] - alpha) < 1e-9:
            return r
    return None


def pct(x):
    return "∞" if x == "inf" else f"{100 * x:.1f}"


def num(x, f="{:.3f}"):
    return "∞" if x == "inf" else f.format(x)


out = []
ev = load("evaluate_K20.json")
if ev:
    out.append("**Plants** (held-out PSNR of the mean colour ĉ over the residual rays, mean U's):\n")
    out.append("| plant | role | train steps | held-out PSNR (dB) | mean U_al | mean U_ep |")
    out.append("|---|---|---|---|---|---|")
    for p in CAL + TEST:
        r = load(f"{p}/maps/residuals.json") or {}
        t = load(f"{p}/model/train_summary.json") or {}
        out.append(f"| {p} | {'calibration' if p in CAL else 'test'} | {t.get('iterations', '?')} | "
                   f"{r.get('psnr', float('nan')):.2f} | {r.get('mean_u_al', 0):.2e} | {r.get('mean_u_ep', 0):.2e} |")
    out.append("")
    out.append("**Table 5 (ours), α = 0.10** — pooled over the 3 test plants; ECE over 0.01…0.99; AUSE of "
               "the method's uncertainty (RMSE sparsification):\n")
    out.append("| method | coverage (%) | per-plant coverage (%) | ECE | AUSE | mean width |")
    out.append("|---|---|---|---|---|---|")
    for name in ["mc_dropout", "uncalibrated_aleatoric", "uncalibrated_epistemic", "conformal_aleatoric",
                 "conformal_epistemic", "conformal", "conformal_plant"]:
        m = method(ev, name)
        if not m:
            continue
        r = row_at(m, 0.10)
        pp = " / ".join(pct(r["coverage_per_plant"][p]) for p in TEST)
        out.append(f"| {name} | {pct(r['coverage_pooled'])} | {pp} | {m['ece']:.3f} | {m['ause']:.4f} | "
                   f"{num(r['mean_width'])} |")
    out.append("")
    out.append("**Table 9 (ours)** — conformal (pooled rays) vs uncalibrated MC-Dropout at each α:\n")
    out.append("| α | target (%) | conformal pooled (%) | conformal per plant p4 / p5 / p6 (%) | q̂ | mean width | "
               "MC-Dropout pooled (%) | MC-Dropout per plant (%) |")
    out.append("|---|---|---|---|---|---|---|---|")
    c, u = method(ev, "conformal"), method(ev, "mc_dropout")
    for a in [0.05, 0.10, 0.15, 0.20]:
        rc, ru = row_at(c, a), row_at(u, a)
        out.append(f"| {a:.2f} | {100 * (1 - a):.0f} | {pct(rc['coverage_pooled'])} | "
                   + " / ".join(pct(rc["coverage_per_plant"][p]) for p in TEST)
                   + f" | {num(rc['scale'])} | {num(rc['mean_width'])} | {pct(ru['coverage_pooled'])} | "
                   + " / ".join(pct(ru["coverage_per_plant"][p]) for p in TEST) + " |")
    out.append("")

rows = []
for k in [5, 10, 20, 50]:
    e = load(f"evaluate_K{k}.json")
    if not e:
        continue
    c, u = method(e, "conformal"), method(e, "mc_dropout")
    rc, ru = row_at(c, 0.10), row_at(u, 0.10)
    ps = [load(f"{p}/maps{'' if k == 20 else f'_K{k}'}/residuals.json") for p in CAL + TEST]
    psnr = sum(x["psnr"] for x in ps if x) / max(1, sum(1 for x in ps if x))
    sec = sum(x["seconds"] for x in ps if x)
    ep = sum(x["mean_u_ep"] for x in ps if x) / max(1, sum(1 for x in ps if x))
    rows.append(f"| 0.10 | {k} | {psnr:.2f} | {ep:.2e} | {pct(rc['coverage_pooled'])} | {c['ece']:.3f} | "
                f"{pct(ru['coverage_pooled'])} | {u['ece']:.3f} | {c['ause']:.4f} | {sec:.1f} s |")
PS_CAL, PS_TEST = ["p1"], ["p4"]  # the p sweep retrains one calibration and one test plant
for p in ["0.05", "0.1", "0.2"]:
    e = load(f"evaluate_p{p}.json")
    if not e:
        continue
    c, u = method(e, "conformal"), method(e, "mc_dropout")
    rc, ru = row_at(c, 0.10), row_at(u, 0.10)
    sub = "maps" if p == "0.1" else f"maps_p{p}"
    ps = [x for x in (load(f"{q}/{sub}/residuals.json") for q in PS_CAL + PS_TEST) if x]
    rows.append(f"| {p} (p1 → p4) | 20 | {sum(x['psnr'] for x in ps) / len(ps):.2f} | "
                f"{sum(x['mean_u_ep'] for x in ps) / len(ps):.2e} | {pct(rc['coverage_pooled'])} | {c['ece']:.3f} | "
                f"{pct(ru['coverage_pooled'])} | {u['ece']:.3f} | {c['ause']:.4f} | {sum(x['seconds'] for x in ps):.1f} s |")
if rows:
    out.append("**Table 8 (ours)** — K and p sweep, α = 0.10 (PSNR and mean U_ep over the residual rays of the "
               "plants; time = K-pass render of all plants' residual rays):\n")
    out.append("| p | K | PSNR (dB) | mean U_ep | conformal coverage (%) | conformal ECE | MC-Dropout coverage (%) | "
               "MC-Dropout ECE | conformal AUSE | render time |")
    out.append("|---|---|---|---|---|---|---|---|---|---|")
    out += rows
splits = sorted(glob.glob(os.path.join(W, "splits", "evaluate_*.json")))
if splits:
    import statistics
    acc = {}
    for f in splits:
        e = json.load(open(f))
        for name in ["conformal", "mc_dropout"]:
            for r in method(e, name)["at_alpha"]:
                acc.setdefault((name, r["alpha"]), []).append(r)
    out.append("")
    out.append(f"**All {len(splits)} splits of the 6 plants into 3 calibration + 3 test plants** (the marginal "
               "guarantee is an average over draws of plants):\n")
    out.append("| method | α | target (%) | mean pooled coverage over splits (%) | min – max over splits (%) | "
               "worst / best single test plant (%) |")
    out.append("|---|---|---|---|---|---|")
    for (name, a), rs in sorted(acc.items()):
        pooled = [r["coverage_pooled"] for r in rs]
        worst = min(min(r["coverage_per_plant"].values()) for r in rs)
        best = max(max(r["coverage_per_plant"].values()) for r in rs)
        out.append(f"| {name} | {a:.2f} | {100 * (1 - a):.0f} | {100 * statistics.mean(pooled):.1f} | "
                   f"{100 * min(pooled):.1f} – {100 * max(pooled):.1f} | {100 * worst:.1f} / {100 * best:.1f} |")
print("\n".join(out))
