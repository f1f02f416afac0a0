"""Scaling of one `psc run` (issue 13): wall time and peak memory as each size grows, the others
fixed at the paper's values (n = 5 sloshing modes, h/W = 0.1, smooth design at tau = 1.6 s, a
61-point depth sweep). Each row is the best of 3 runs of the release binary (wall by the
clock, process start included; peak resident memory by /usr/bin/time).

    cargo build --release && python3 benches/scaling/scaling.py > benches/scaling/scaling.md
    PSC_BIN=/other/target/release/psc python3 benches/scaling/scaling.py    # another build
    python3 benches/scaling/scaling.py "Monte Carlo"    # only the studies whose name contains it

Prints a Markdown table and, per size, the fitted growth exponent (log-log slope).
"""

import copy
import json
import math
import os
import pathlib
import subprocess
import sys
import tempfile
import time

ROOT = pathlib.Path(__file__).resolve().parents[2]
# PSC_BIN=path times another build of psc (e.g. an older commit's, side by side).
BIN = pathlib.Path(os.environ.get("PSC_BIN", ROOT / "target" / "release" / "psc"))
BASE = json.loads((ROOT / "problems" / "robust-vs-minimal-hw01.json").read_text())


def problem(modes=5, extra=0, objective=None, sweep=61, grid=None, monte_carlo=None, frontier=None):
    p = copy.deepcopy(BASE)
    p["name"] = "scaling"
    p.pop("description", None)
    p["plant"]["modes"] = modes
    p["simulation"]["modes"] = modes
    d = {"label": "d", "smoothness": "smooth", "tau": 1.6, "extra_degrees": extra}
    if objective:
        d["objective"] = objective
    elif extra:
        d["objective"] = {"kind": "energy"}
    p["designs"] = [d]
    rob = {"tolerance_pct": 5.0}
    if sweep:
        rob["depth"] = {"range": [-0.3, 0.3], "points": sweep}
    if grid:
        rob["grid"] = {"depth_points": grid, "cable_points": grid}
    if monte_carlo:
        rob["monte_carlo"] = {"samples": monte_carlo, "seed": 7, "depth": {"normal": 0.10},
                              "cable_length": {"uniform": 0.20},
                              "damping_ratio": {"uniform": [0.0, 0.02]}}
    p["robustness"] = rob
    if frontier:
        p["frontier"] = {"tau": {"range": [1.3, 2.0], "points": frontier}}
    return p


def measure(p):
    with tempfile.NamedTemporaryFile("w", suffix=".json", delete=False) as f:
        json.dump(p, f)
    best = float("inf")
    for _ in range(3):
        t0 = time.perf_counter()
        r = subprocess.run(
            ["/usr/bin/time", "-f", "%M", str(BIN), "run", f.name],
            capture_output=True, text=True,
        )
        best = min(best, time.perf_counter() - t0)
        assert r.returncode == 0, r.stderr
    kb = r.stderr.strip().split("\n")[-1]
    return best, int(kb) / 1024.0


def slope(xs, ys):
    pairs = [(x, y) for x, y in zip(xs, ys) if x > 0]
    lx = [math.log(x) for x, _ in pairs]
    ly = [math.log(y) for _, y in pairs]
    mx, my = sum(lx) / len(lx), sum(ly) / len(ly)
    return sum((a - mx) * (b - my) for a, b in zip(lx, ly)) / sum((a - mx) ** 2 for a in lx)


STUDIES = [
    ("modes n (61-point depth sweep)", [1, 3, 5, 10, 20], lambda n: problem(modes=n)),
    ("extra degrees (energy objective)", [0, 8, 16, 24], lambda e: problem(extra=e, sweep=0)),
    ("sweep points", [61, 241, 1001], lambda s: problem(sweep=s)),
    ("grid side g (g² cells, no sweep)", [21, 41, 81], lambda g: problem(sweep=0, grid=g)),
    ("minimax band points (depth, 8 extra)", [7, 21, 41],
     lambda b: problem(extra=8, sweep=0, objective={"kind": "minimax", "depth": 0.15, "points": b})),
    ("minimax 2-D side b (b², 8 extra)", [21, 41],
     lambda b: problem(extra=8, sweep=0,
                       objective={"kind": "minimax", "depth": 0.15, "cable_length": 0.2, "points": b})),
    ("Monte Carlo samples (issue 12 distributions, no sweep)", [1000, 10000],
     lambda m: problem(sweep=0, monte_carlo=m)),
    ("frontier τ points (one family, 61-point depth sweep)", [5, 15, 45],
     lambda k: problem(frontier=k)),
]


def main():
    print("| size | value | wall (s) | peak memory (MB) |")
    print("|---|---|---|---|")
    growth = []
    only = sys.argv[1] if len(sys.argv) > 1 else ""
    for name, values, make in (s for s in STUDIES if only in s[0]):
        times = []
        for v in values:
            wall, mb = measure(make(v))
            times.append(wall)
            print(f"| {name} | {v} | {wall:.3f} | {mb:.0f} |")
        growth.append((name, slope(values, times) if len(values) > 1 else float("nan")))
    print()
    for name, k in growth:
        print(f"- {name}: wall ∝ size^{k:.2f}")


if __name__ == "__main__":
    main()
