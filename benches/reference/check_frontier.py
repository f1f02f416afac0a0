#!/usr/bin/env python3
"""Independent re-check of a psc frontier (issue 12.1) with the Python reference (reference.py).

    check_frontier.py RESULT.json PROBLEM.json [--per-family K] [--params depth,cable_length]
                      [--jobs J]

From the *reported* numbers only (each point's τ, manoeuvre time and Legendre coefficients;
the baselines' steps), with reference.py's own tank model (Eq. 26), rows (quadrature of
e^{A(τ−t)} b P̃_j) and nonlinear simulator (scipy DOP853 on Eq. 18):

  * rows: the linear residual at T (accelerate, cruise by expm, decelerate) relative to TORB's
    linear residual on the design tank must be ≤ 1e-6; v(τ) = v_f; max |ü| ≤ a_max (1 + 1e-9)
    from the exact extrema of the polynomial; the travel s_a + v_f t_c + s_d = d to 1e-9·d;
  * widths: Vib% of TORB (TORB re-simulated on every perturbed tank) on the problem's sweep
    factors, the band grown from nominal, its edges by linear interpolation, as psc defines it;
    |width_psc − width_reference| ≤ 0.02 (the issue's bound);
  * Pareto: recomputed from the JSON's points by brute force, it must equal the JSON's sets.

K points per family (evenly spaced over its ok points, ends included; default 3) and every
baseline are re-simulated; --per-family 0 checks every point (slow: ~70 nonlinear solves each).
Exit status 1 on any failure. Needs numpy, scipy (and reference.py's imports: cvxpy).
"""

import argparse
import json
import math
import os
import pathlib
import sys
from multiprocessing import Pool

HERE = pathlib.Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402
from numpy.polynomial import legendre as npleg  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

import reference as ref  # noqa: E402

WIDTH_BOUND = 0.02


factors = ref.factors


def tank(problem, depth=0.0, cable=0.0, zeta=None):
    """The simulation tank with depth and cable length × (1 + factor), liquid damping `zeta`."""
    return ref.perturbed_tank(problem["plant"], problem.get("simulation", {}), depth, cable, zeta)


def simulate_steps(t, steps, rtol, atol):
    """Nonlinear response to a piecewise-constant ü given as (time, jump) steps."""
    x = np.zeros(2 * (t.n + 1))
    steps = sorted(steps)
    level, t_prev = 0.0, 0.0
    for time, jump in steps:
        if time > t_prev + 1e-12:
            r = solve_ivp(lambda _t, y, a=level: t.rhs_nonlinear(y, a), (t_prev, time), x,
                          method="DOP853", rtol=rtol, atol=atol)
            assert r.success, r.message
            x = r.y[:, -1]
            t_prev = time
        level += jump
    return x


def torb_steps(lim):
    a, v, d = lim["max_acceleration"], lim["max_velocity"], lim["distance"]
    t1 = v / a
    tc = d / v - t1
    return [(0.0, a), (t1, -a), (t1 + tc, -a), (2 * t1 + tc, a)]


def vib_pct(problem, cmd, depth, cable, rtol, atol, zeta=None):
    """Vib% of TORB of one command on one perturbed tank: cmd is ("psc", c, tau, tc) or ("steps", steps)."""
    t = tank(problem, depth, cable, zeta)
    lim = problem["limits"]
    x_torb = simulate_steps(t, torb_steps(lim), rtol, atol)
    if cmd[0] == "psc":
        _, c, tau, tc = cmd
        x, _ = ref.simulate(t, np.array(c), tau, tc, rtol, atol)
    else:
        x = simulate_steps(t, cmd[1], rtol, atol)
    return 100.0 * t.vib_amp(x) / t.vib_amp(x_torb)


def band(problem, cmd, param, tol, rtol, atol):
    spec = problem["robustness"][param]
    fs = factors(spec["range"], spec["points"])
    i0 = min(range(len(fs)), key=lambda i: abs(fs[i]))
    tol_in = tol * (1 + 1e-6)
    at = lambda f: vib_pct(problem, cmd, f if param == "depth" else 0.0,
                           f if param == "cable_length" else 0.0, rtol, atol)
    v0 = at(fs[i0])
    if v0 > tol_in:
        return 0.0, 1
    cross = lambda a, b: a[0] + (tol - a[1]) * (b[0] - a[0]) / (b[1] - a[1])
    sims = 1
    edges = []
    for step in (1, -1):
        prev = (fs[i0], v0)
        i = i0 + step
        edge = None
        while 0 <= i < len(fs):
            v = at(fs[i])
            sims += 1
            if v > tol_in:
                edge = cross(prev, (fs[i], v))
                break
            prev = (fs[i], v)
            i += step
        edges.append(fs[-1 if step > 0 else 0] if edge is None else edge)
    return edges[0] - edges[1], sims


def linear_residual(problem, c, tau, tc):
    """max |x(T)| of the linear model (design tank) by reference.py's rows and expm."""
    t = ref.tank_from_spec(problem["plant"])
    R = ref.residual_rows(t, tau, len(c) - 1)
    xa = R @ np.array(c)
    x = scipy.linalg.expm(t.A * tc) @ xa if tc > 0 else xa
    x = scipy.linalg.expm(t.A * tau) @ x - xa
    return float(np.abs(x).max()), t


def torb_linear(problem, t):
    lim = problem["limits"]
    x = np.zeros(len(t.b))
    level, t_prev = 0.0, 0.0
    for time, jump in sorted(torb_steps(lim)):
        dt = time - t_prev
        if dt > 1e-12:
            # exact for constant input: x ← e^{A dt} x + A⁻¹(e^{A dt} − I) b level
            E = scipy.linalg.expm(t.A * dt)
            x = E @ x + np.linalg.solve(t.A, (E - np.eye(len(x))) @ t.b) * level
            t_prev = time
        level += jump
    return float(np.abs(x).max())


def check_point(job):
    problem, label, p, params, tol, rtol, atol = job
    lim = problem["limits"]
    c, tau, T = p["basis_coefficients"], p["tau"], p["manoeuvre_time"]
    tc = T - 2 * tau
    out = {"label": label, "tau": tau, "fail": []}
    lin, t = linear_residual(problem, c, tau, tc)
    rel = lin / torb_linear(problem, t)
    peak, _, _ = ref.max_abs_acc(c)
    out["linear_rel"], out["peak"] = rel, peak
    if rel > 1e-6:
        out["fail"].append(f"linear residual {rel:.2e} of TORB's")
    if peak > lim["max_acceleration"] * (1 + 1e-9):
        out["fail"].append(f"max |ü| = {peak} > a_max")
    if abs(tau * c[0] - lim["max_velocity"]) > 1e-9:
        out["fail"].append(f"v(τ) = {tau * c[0]}")
    # The travel: s_a, the cruise at v_f, and the deceleration stage −ü entered at v_f (s_d,
    # reference.py's own quadrature of ∫ t ü): u(T) = d to 1e-9·d.
    travel = ref.accel_distance(c, tau) + lim["max_velocity"] * tc + ref.decel_distance(c, tau)
    out["distance_error"] = travel - lim["distance"]
    if abs(travel - lim["distance"]) > 1e-9 * lim["distance"]:
        out["fail"].append(f"u(T) − d = {travel - lim['distance']:.3e} m")
    check_widths(out, problem, ("psc", c, tau, tc), p["widths"], params, tol, rtol, atol)
    return out


def check_baseline(job):
    problem, b, steps, params, tol, rtol, atol = job
    out = {"label": b["label"], "tau": None, "fail": []}
    cmd = ("steps", [tuple(s) for s in steps])
    check_widths(out, problem, cmd, b["widths"], params, tol, rtol, atol)
    return out


def check_widths(out, problem, cmd, widths, params, tol, rtol, atol):
    """The reference's width of each parameter beside psc's, into `out` (failures beyond the bound)."""
    for param in params:
        w_ref, sims = band(problem, cmd, param, tol, rtol, atol)
        w = widths[param]
        out[param] = (w, w_ref, sims)
        if abs(w - w_ref) > WIDTH_BOUND:
            out["fail"].append(f"{param} width {w:.4f} vs reference {w_ref:.4f}")


def pareto_failures(f):
    fails = []
    for param in ("depth", "cable_length", "frequency"):
        got = f["pareto"].get(param)
        if got is None:
            continue
        pts = []
        for fam in f["families"]:
            for p in fam["points"]:
                if p["status"] == "ok" and param in p.get("widths", {}):
                    pts.append((fam["label"], p["tau"], p["manoeuvre_time"], p["widths"][param]))
        for b in f["baselines"]:
            if param in b["widths"]:
                pts.append((b["label"], None, b["manoeuvre_time"], b["widths"][param]))
        beats = lambda q, p: q[2] <= p[2] and q[3] >= p[3] and (q[2] < p[2] or q[3] > p[3])
        front = {(p[0], p[1]) for p in pts if not any(beats(q, p) for q in pts)}
        have = {(q["label"], q.get("tau")) for q in got}
        if front != have:
            fails.append(f"pareto {param}: expected {sorted(front, key=str)}, JSON has {sorted(have, key=str)}")
    return fails


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("result")
    ap.add_argument("problem")
    ap.add_argument("--per-family", type=int, default=3)
    ap.add_argument("--params", default=None)
    ap.add_argument("--jobs", type=int, default=os.cpu_count() or 1)
    a = ap.parse_args()
    result = json.load(open(a.result))
    problem = json.load(open(a.problem))
    f = result["frontier"]
    sim = problem.get("simulation", {})
    rtol, atol = sim.get("rtol", 1e-10), sim.get("atol", 1e-12)
    tol = f["tolerance_pct"]
    params = a.params.split(",") if a.params else [
        p for p in ("depth", "cable_length") if p in problem["robustness"]]
    jobs = []
    for fam in f["families"]:
        ok = [p for p in fam["points"] if p["status"] == "ok"]
        k = a.per_family
        pick = ok if k <= 0 or k >= len(ok) else [ok[round(i * (len(ok) - 1) / (k - 1))] for i in range(k)] if k > 1 else ok[:1]
        jobs += [(problem, fam["label"], p, params, tol, rtol, atol) for p in pick]
    steps = {b["label"]: b["steps"] for b in result["baselines"]}
    bjobs = [(problem, b, steps[b["label"]], params, tol, rtol, atol) for b in f["baselines"]]
    with Pool(a.jobs) as pool:
        rows = pool.map(check_point, jobs) + pool.map(check_baseline, bjobs)
    worst = 0.0
    pareto = pareto_failures(f)
    failures = list(pareto)
    print(f"{'command':<16} {'tau':>6} " + " ".join(f"{p + ' psc/ref':>24}" for p in params))
    for r in rows:
        cells = []
        for p in params:
            w, w_ref, _ = r[p]
            worst = max(worst, abs(w - w_ref))
            cells.append(f"{w:>11.4f} {w_ref:>11.4f} ")
        tau = "" if r["tau"] is None else f"{r['tau']:.3f}"
        print(f"{r['label']:<16} {tau:>6} " + " ".join(cells))
        failures += [f"{r['label']} τ {r['tau']}: {m}" for m in r["fail"]]
    lin = [r["linear_rel"] for r in rows if "linear_rel" in r]
    print(f"\n{len(rows)} commands re-simulated; largest |Δwidth| = {worst:.2e} (bound {WIDTH_BOUND}); "
          f"largest linear residual / TORB's = {max(lin):.2e}; largest |u(T) − d| = "
          f"{max(abs(r['distance_error']) for r in rows if 'distance_error' in r):.2e} m; Pareto sets recomputed: "
          f"{'consistent' if not pareto else 'INCONSISTENT'}")
    for m in failures:
        print("FAIL", m)
    sys.exit(1 if failures else 0)


if __name__ == "__main__":
    main()
