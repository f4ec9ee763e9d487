#!/usr/bin/env python3
"""Lines up the viewer's slow frames with the machine's own pauses (docs/performance.md, "Viewer").

    viewer_stalls.py FRAMES.csv HICCUPS.csv [--limit-ms 33]

FRAMES.csv: `plantnerf-viewer ... --frame-log` (frame, start_s, parts..., total; ms).
HICCUPS.csv: `bench_hiccup --mode sleep --log` run at the same time (cpu, end_s, gap_ms): the
intervals in which a SCHED_FIFO thread pinned to that CPU could not run. For every frame over the
limit it prints the time that each CPU lost inside the frame; "machine-wide" is the time lost on
every CPU at once. The UI thread runs on one CPU at a time, so it lost at least about as much as
the least-hit CPU: "frame - least lost" is what is left for the viewer's own work ("frame -
machine-wide" is a stricter bound). Ends with a summary line; exit status 0 (a report, not a test).
"""
import csv
import sys


def read_rows(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def intervals(gaps, cpu):
    return [(float(g["end_s"]) - float(g["gap_ms"]) / 1e3, float(g["end_s"]))
            for g in gaps if int(g["cpu"]) == cpu]


def overlap_ms(a0, a1, spans):
    return 1e3 * sum(max(0.0, min(a1, b1) - max(a0, b0)) for b0, b1 in spans)


def common_ms(a0, a1, per_cpu):
    """Time inside [a0, a1] that lies in a gap on every CPU."""
    pieces = [(max(a0, b0), min(a1, b1)) for b0, b1 in per_cpu[0] if min(a1, b1) > max(a0, b0)]
    for spans in per_cpu[1:]:
        pieces = [(max(p0, b0), min(p1, b1)) for p0, p1 in pieces for b0, b1 in spans
                  if min(p1, b1) > max(p0, b0)]
    return 1e3 * sum(p1 - p0 for p0, p1 in pieces)


def main(argv):
    if len(argv) < 3:
        print(__doc__)
        return 2
    limit = float(argv[argv.index("--limit-ms") + 1]) if "--limit-ms" in argv else 33.0
    frames = read_rows(argv[1])
    gaps = read_rows(argv[2])
    cpus = sorted({int(g["cpu"]) for g in gaps}) or [0]
    per_cpu = [intervals(gaps, c) for c in cpus]
    slow = [f for f in frames if float(f["total"]) > limit]
    print(f"{len(frames)} frames, {len(slow)} over {limit:g} ms; {len(gaps)} gaps on {len(cpus)} CPUs")
    print("| frame | total ms | lost per CPU ms | machine-wide ms | frame - least lost ms | "
          "frame - machine-wide ms |")
    print("|---:|---:|---|---:|---:|---:|")
    worst_left = 0.0
    explained = 0
    for f in slow:
        a0 = float(f["start_s"])
        total = float(f["total"])
        a1 = a0 + total / 1e3
        lost = [overlap_ms(a0, a1, spans) for spans in per_cpu]
        common = common_ms(a0, a1, per_cpu)
        left = total - min(lost)
        worst_left = max(worst_left, left)
        explained += left <= limit
        print(f"| {f['frame']} | {total:.1f} | {' / '.join(f'{x:.1f}' for x in lost)} | "
              f"{common:.1f} | {left:.1f} | {total - common:.1f} |")
    others = [float(f["total"]) for f in frames if float(f["total"]) <= limit]
    print(f"summary: {len(slow)} frames over {limit:g} ms, {explained} of them within {limit:g} ms "
          f"once the least-hit CPU's lost time is taken out (worst left {worst_left:.1f} ms); "
          f"the other frames' max {max(others) if others else 0:.1f} ms")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv))
