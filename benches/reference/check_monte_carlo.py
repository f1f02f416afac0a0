#!/usr/bin/env python3
"""Independent re-check of a psc Monte Carlo block (issue 12.2) with the Python reference.

    check_monte_carlo.py RESULT.json PROBLEM.json MONTE_CARLO.csv [--every K] [--fresh N]
                         [--commands minimal,derivative] [--jobs J]

Three checks, from psc's reported numbers and reference.py's own model and simulator (Eq. 26
tank, scipy DOP853 on Eq. 18, TORB re-simulated on every sampled tank):

  1. statistics: within_tolerance, its Wilson 95% interval, mean, p50, p95 (type 7) and max of
     every command, recomputed from the per-sample Vib% of the CSV, must equal the JSON's
     (relative 1e-12);
  2. samples: every K-th sampled plant of the CSV (depth and cable factors, damping ratio)
     re-simulated here must give psc's per-sample Vib% (relative 1e-4, or 1e-6 absolute);
  3. fresh draws: N plants drawn here with numpy's own generator from the problem's
     distributions (truncated normal at ±3σ, uniform), simulated here; the fraction within
     tolerance is printed beside psc's Wilson interval, and whether it falls inside (two
     honest estimates of the same probability; an N-sample estimate lands in the other's 95%
     interval about 95% of the time when N ≫ psc's samples, less for comparable N).

Exit status 1 when check 1 or 2 fails. Needs numpy and scipy (and reference.py's cvxpy import).
"""

import argparse
import csv
import json
import math
import sys
from multiprocessing import Pool

import numpy as np

import check_frontier as cf

Z95 = 1.959963984540054


def wilson(k, n):
    p = k / n
    d = 1 + Z95 * Z95 / n
    c = (p + Z95 * Z95 / (2 * n)) / d
    h = Z95 * math.sqrt(p * (1 - p) / n + Z95 * Z95 / (4 * n * n)) / d
    return [c - h, c + h]


def type7(sorted_v, q):
    h = (len(sorted_v) - 1) * q
    lo = math.floor(h)
    hi = min(lo + 1, len(sorted_v) - 1)
    return sorted_v[lo] + (h - lo) * (sorted_v[hi] - sorted_v[lo])


def commands(result):
    out = {}
    for d in result["designs"]:
        if d.get("basis_coefficients"):
            out[d["label"]] = (("psc", d["basis_coefficients"], d["tau"], d["cruise_time"]), d)
    for b in result["baselines"]:
        out[b["label"] + " (shaper)"] = (("steps", [tuple(s) for s in b["steps"]]), b)
    return out


def one(job):
    problem, cmd, depth, cable, zeta, rtol, atol = job
    return cf.vib_pct(problem, cmd, depth, cable, rtol, atol, zeta)


def draw(spec, rng):
    def rel(d):
        if d is None:
            return 0.0
        if "normal" in d:
            while True:
                z = rng.standard_normal()
                if abs(z) <= 3.0:
                    return d["normal"] * z
        return rng.uniform(-d["uniform"], d["uniform"])

    depth = rel(spec.get("depth"))
    cable = rel(spec.get("cable_length"))
    z = spec.get("damping_ratio")
    zeta = rng.uniform(*z["uniform"]) if z else None
    return depth, cable, zeta


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result")
    ap.add_argument("problem")
    ap.add_argument("csv")
    ap.add_argument("--every", type=int, default=50)
    ap.add_argument("--fresh", type=int, default=0)
    ap.add_argument("--commands", default=None)
    ap.add_argument("--jobs", type=int, default=1)
    ap.add_argument("--seed", type=int, default=2026)
    a = ap.parse_args()
    result = json.load(open(a.result))
    problem = json.load(open(a.problem))
    sim = problem.get("simulation", {})
    rtol, atol = sim.get("rtol", 1e-10), sim.get("atol", 1e-12)
    mc = problem["robustness"]["monte_carlo"]
    tol = problem["robustness"].get("tolerance_pct", 5.0)
    rows = list(csv.DictReader(open(a.csv)))
    cmds = commands(result)
    chosen = a.commands.split(",") if a.commands else list(cmds)
    failures = []
    # 1. statistics from the CSV's per-sample values
    for label, (_, owner) in cmds.items():
        v = sorted(float(r[label]) for r in rows)
        n = len(v)
        k = sum(x <= tol * (1 + 1e-6) for x in v)
        got = owner["robustness"]["monte_carlo"]
        want = {"within_tolerance": k / n, "mean": sum(v) / n, "p50": type7(v, 0.5),
                "p95": type7(v, 0.95), "max": v[-1]}
        for key, x in want.items():
            if abs(got[key] - x) > 1e-12 * max(1.0, abs(x)):
                failures.append(f"{label}: {key} {got[key]} vs {x} from the CSV")
        lo, hi = wilson(k, n)
        if max(abs(got["within_tolerance_ci95"][0] - lo), abs(got["within_tolerance_ci95"][1] - hi)) > 1e-12:
            failures.append(f"{label}: ci95 {got['within_tolerance_ci95']} vs {[lo, hi]}")
    print(f"1. statistics of {len(cmds)} commands over {len(rows)} samples recomputed from the CSV: "
          f"{'equal' if not failures else 'DIFFERENT'}")
    # 2. psc's samples re-simulated
    picked = rows[:: a.every]
    jobs, keys = [], []
    for r in picked:
        for label in chosen:
            zeta = float(r["damping_ratio"]) if r.get("damping_ratio") not in (None, "") else None
            jobs.append((problem, cmds[label][0], float(r["depth_factor"] or 0), float(r["cable_factor"] or 0),
                         zeta, rtol, atol))
            keys.append((r["sample"], label, float(r[label])))
    with Pool(a.jobs) as pool:
        got = pool.map(one, jobs)
    worst = 0.0
    for (sample, label, psc_v), ref_v in zip(keys, got):
        err = abs(ref_v - psc_v)
        rel = err / max(abs(psc_v), 1e-300)
        worst = max(worst, rel)
        if err > 1e-6 and rel > 1e-4:
            failures.append(f"sample {sample} {label}: psc {psc_v} vs reference {ref_v}")
    print(f"2. {len(picked)} samples × {len(chosen)} commands re-simulated: largest relative "
          f"difference of Vib% {worst:.2e} (bound 1e-4)")
    # 3. fresh draws
    if a.fresh > 0:
        rng = np.random.default_rng(a.seed)
        plants = [draw(mc, rng) for _ in range(a.fresh)]
        jobs = [(problem, cmds[label][0], d, c, z, rtol, atol) for (d, c, z) in plants for label in chosen]
        with Pool(a.jobs) as pool:
            vals = pool.map(one, jobs)
        for i, label in enumerate(chosen):
            v = vals[i:: len(chosen)]
            k = sum(x <= tol * (1 + 1e-6) for x in v)
            ci = cmds[label][1]["robustness"]["monte_carlo"]["within_tolerance_ci95"]
            psc_f = cmds[label][1]["robustness"]["monte_carlo"]["within_tolerance"]
            inside = ci[0] <= k / len(v) <= ci[1]
            flo, fhi = wilson(k, len(v))
            print(f"3. {label}: fresh fraction {k / len(v):.4f} [{flo:.4f}, {fhi:.4f}] over {len(v)} plants; "
                  f"psc {psc_f:.4f} [{ci[0]:.4f}, {ci[1]:.4f}]: {'inside' if inside else 'OUTSIDE'} psc's interval, "
                  f"psc {'inside' if flo <= psc_f <= fhi else 'OUTSIDE'} the fresh one")
    for m in failures:
        print("FAIL", m)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
