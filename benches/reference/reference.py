#!/usr/bin/env python3
"""Independent Python reference of psc (Alshaya & Almujarrab 2021, polynomial shaped commands).

numpy/scipy + cvxpy (Clarabel). Reads a psc problem JSON (suspended_tank plant), designs every
listed design and prints one JSON document on stdout:

  * plant: Graham–Rodriguez equivalent mechanical model (Eq. 26a–26i) coupled to the pendulum,
    linear model Eq. 19 as M Θ̈ + C Θ̇ + K Θ = B ü with Θ = [θ, q_1..q_n];
  * ü(t) = Σ c_j P̃_j(t/τ) on the acceleration stage, P̃_j the shifted Legendre polynomials on [0, 1];
  * exact residual rows x(τ) = ∫₀^τ e^{A(τ−t)} b P̃_j(t/τ) dt by composite Gauss–Legendre
    quadrature with scipy.linalg.expm evaluated at every node (no propagation, no modal form);
  * minimal PSC (extra_degrees = 0): the square system E c = f solved directly;
  * energy PSC (extra_degrees > 0): min ∫₀^τ ü² dt subject to E c = f and |ü| ≤ a_max on a dense
    grid (plus the exact extrema of any violating iterate), cvxpy + Clarabel;
  * "tau": "min": the smallest τ = k·grid ≥ v_f / a_max with a feasible design;
  * the whole manoeuvre (accelerate, cruise, decelerate with −ü) simulated with
    scipy.integrate.solve_ivp (DOP853, rtol 1e-10, atol 1e-12 unless the problem says otherwise)
    on the nonlinear Eq. 18 (full mass matrix solved at every evaluation), and Vib.Amp (Eq. 25).

  * robustness sweeps (when the problem has `robustness`): every depth / cable-length factor
    (and grid cell, `robustness.grid`) rebuilds the perturbed simulation tank, re-simulates TORB
    (bang–coast–bang, one solve_ivp per constant piece) and every design on it with the same
    solve_ivp settings, and reports Vib% = 100 · Vib.Amp(design) / Vib.Amp(TORB) per point (the
    step amplitude of K⁻¹ B a_max instead where TORB leaves less than 1e-3 of it, as psc);
    --no-sweep leaves them out.

Usage: reference.py PROBLEM.json [--no-sim] [--no-sweep]
"""

import os
import time

T_START = time.perf_counter()
# Small dense matrices: BLAS threads only add overhead (and thrash on a shared machine).
for _v in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_v, "1")

import json  # noqa: E402
import math  # noqa: E402
import sys  # noqa: E402
import warnings  # noqa: E402

import cvxpy as cp  # noqa: E402
import numpy as np  # noqa: E402
import scipy.linalg  # noqa: E402
from numpy.polynomial import legendre as npleg  # noqa: E402
from scipy.integrate import solve_ivp  # noqa: E402

T_IMPORTED = time.perf_counter()
warnings.filterwarnings("ignore", message="Solution may be inaccurate")

ACCEL_TOL = 1e-9  # relative slack of the final exact |ü| ≤ a_max check


# ----------------------------------------------------------------------------------------------
# Plant (Eq. 26a–26i, Eq. 18, Eq. 19)


class Tank:
    def __init__(self, W, H, mc, Ic, h, rho, zeta, l, g, n):
        self.W, self.H, self.mc, self.Ic = W, H, mc, Ic
        self.h, self.rho, self.zeta, self.l, self.g, self.n = h, rho, zeta, l, g, n
        pi = math.pi
        mf = rho * W * h  # per unit depth
        k = np.array([2 * i - 1 for i in range(1, n + 1)], dtype=float)
        self.mf = mf
        self.m = 8 * mf * np.tanh(k * pi * h / W) / (pi**3 * k**3 * h / W)  # 26a
        x = k * pi * h / (2 * W)
        self.hi = h * (0.5 - np.tanh(x) / x)  # 26b
        ki = 8 * mf * g * np.tanh(k * pi * h / W) ** 2 / (pi**2 * k**2 * h)  # 26c
        self.w = np.sqrt(ki / self.m)  # 26e (= sqrt(k_i/m_i))
        self.m0 = mf - self.m.sum()  # 26f
        self.h0 = -(self.m * self.hi).sum() / self.m0  # 26g
        IF = mf / 12 * (h * h - 3 * W * W + 768 * W**3 / (pi**5 * h) * (np.tanh(x) / k**5).sum())  # 26i
        self.I0 = IF - self.m0 * self.h0**2 - (self.m * self.hi**2).sum()  # 26h
        self.lc = l + H / 2
        self.l0 = l + H - h / 2 + self.h0
        self.li = l + H - h / 2 - self.hi
        self.Ieq = Ic + mc * self.lc**2 + self.I0 + self.m0 * self.l0**2 + (self.m * self.li**2).sum()
        self.Ml = mc * self.lc + self.m0 * self.l0 + (self.m * self.li).sum()
        N = n + 1
        M = np.zeros((N, N))
        K = np.zeros((N, N))
        C = np.zeros((N, N))
        B = np.zeros(N)
        M[0, 0] = self.Ieq
        M[0, 1:] = M[1:, 0] = -self.m * self.li
        M[1:, 1:] = np.diag(self.m)
        K[0, 0] = self.Ml * g
        K[0, 1:] = K[1:, 0] = -g * self.m
        K[1:, 1:] = np.diag(self.w**2 * self.m)
        C[1:, 1:] = np.diag(2 * zeta * self.w * self.m)  # 26d
        B[0] = self.Ml
        B[1:] = -self.m
        self.M, self.K, self.C, self.B = M, K, C, B
        Minv = np.linalg.inv(M)
        A = np.zeros((2 * N, 2 * N))
        A[:N, N:] = np.eye(N)
        A[N:, :N] = -Minv @ K
        A[N:, N:] = -Minv @ C
        b = np.concatenate([np.zeros(N), Minv @ B])
        self.A, self.b = A, b
        self.rho_A = np.abs(np.linalg.eigvals(A)).max()
        self.wn = np.sqrt(np.maximum(scipy.linalg.eigh(K, M, eigvals_only=True), 0.0))  # Eq. 2

    def rhs_nonlinear(self, x, acc):
        """Eq. 18a/18b: full mass matrix, solved with numpy."""
        n = self.n
        th, q = x[0], x[1 : n + 1]
        dth, dq = x[n + 1], x[n + 2 :]
        s, c = math.sin(th), math.cos(th)
        m, li, w, g = self.m, self.li, self.w, self.g
        Mn = self.M.copy()
        Mn[0, 0] += (m * q * q).sum()
        smq = (m * q).sum()
        r = np.empty(n + 1)
        r[0] = self.Ml * acc * c - 2 * (m * q * dq).sum() * dth - (self.Ml * g - acc * smq) * s + smq * g * c
        r[1:] = -m * acc * c - 2 * self.zeta * w * m * dq - (w * w - dth * dth) * m * q + m * g * s
        dd = np.linalg.solve(Mn, r)
        return np.concatenate([x[n + 1 :], dd])

    def vib_amp(self, x):
        """Eq. 25."""
        N = self.n + 1
        wts = np.full(N, 1.0 / self.h)
        wts[0] = 1.0
        return float((wts * np.sqrt(x[:N] ** 2 + (x[N:] / self.wn) ** 2)).sum())


def tank_from_spec(p, modes=None, zeta=None):
    assert p["kind"] == "suspended_tank", "reference.py handles suspended_tank plants only"
    c, liq = p["container"], p["liquid"]
    return Tank(
        c["width"], c["height"], c["mass"], c["inertia"],
        liq["depth"], liq["density"],
        liq.get("damping_ratio", 0.0) if zeta is None else zeta,
        p["cable_length"], p.get("gravity", 9.81),
        p.get("modes", 1) if modes is None else modes,
    )


# ----------------------------------------------------------------------------------------------
# Shifted Legendre basis on s ∈ [0, 1]


def leg_values(s, m):
    """V[k, j] = P̃_j(s_k)."""
    return npleg.legvander(2.0 * np.asarray(s, dtype=float) - 1.0, m)


def leg_slopes(s, m):
    """d/ds P̃_j(s) at s (scalar)."""
    out = np.zeros(m + 1)
    for j in range(m + 1):
        e = np.zeros(m + 1)
        e[j] = 1.0
        out[j] = 2.0 * npleg.legval(2.0 * s - 1.0, npleg.legder(e)) if j > 0 else 0.0
    return out


def max_abs_acc(c):
    """Exact max |Σ c_j P̃_j(s)| on [0, 1]: endpoints and the real roots of the derivative."""
    cand = [-1.0, 1.0]
    if len(c) > 2:
        r = npleg.legroots(npleg.legder(c))
        r = r[np.abs(r.imag) < 1e-9].real if np.iscomplexobj(r) else r
        cand += [x for x in r if -1.0 <= x <= 1.0]
    cand = np.array(cand)
    v = np.abs(npleg.legval(cand, c))
    k = int(np.argmax(v))
    return float(v[k]), (cand[k] + 1) / 2, cand


# ----------------------------------------------------------------------------------------------
# Exact rows


def residual_rows(tank, tau, m):
    """R[:, j] = ∫₀^τ e^{A(τ−t)} b P̃_j(t/τ) dt by composite Gauss–Legendre quadrature.

    Panels of length H with ρ(A)·H ≤ 1, (m+1)//2 + 20 nodes each (the polynomial factor is
    integrated exactly, the exponential one far below rounding). The kernel at the nodes of the
    last panel comes from one batched scipy.linalg.expm; earlier panels are shifted by powers of
    e^{AH} (e^{A(τ−t)} = e^{AH·k} e^{A(τ−t−kH)}).
    """
    panels = max(1, math.ceil(tank.rho_A * tau))
    nodes = (m + 1) // 2 + 20
    xg, wg = npleg.leggauss(nodes)  # on [−1, 1]
    H = tau / panels
    xi = (xg + 1) / 2  # node position inside a panel, [0, 1]
    kern = scipy.linalg.expm(tank.A[None, :, :] * (H * (1 - xi))[:, None, None]) @ tank.b  # (Q, 2N)
    phi = scipy.linalg.expm(tank.A * H)
    R = np.zeros((len(tank.b), m + 1))
    for p in range(panels - 1, -1, -1):  # kern = e^{A(τ − t)} b at the nodes of panel p
        V = leg_values((p + xi) * H / tau, m)  # (Q, m+1)
        R += (kern * (wg / 2 * H)[:, None]).T @ V
        kern = kern @ phi.T
    return R


def exact_rows(tank, tau, smoothness, m, vf):
    R = residual_rows(tank, tau, m)
    rows = [r / np.abs(r).max() if np.abs(r).max() > 0 else r for r in R]
    rhs = [0.0] * len(rows)
    vel = np.zeros(m + 1)
    vel[0] = 1.0  # ∫₀¹ P̃_j = δ_j0: τ c_0 = v_f (Eq. 21)
    rows.append(vel)
    rhs.append(vf / tau)
    if smoothness in ("semismooth", "smooth"):  # Eq. 22
        for s in (0.0, 1.0):
            rows.append(leg_values([s], m)[0])
            rhs.append(0.0)
    if smoothness == "smooth":  # Eq. 23
        for s in (0.0, 1.0):
            d = leg_slopes(s, m)
            rows.append(d / max(1.0, np.abs(d).max()))
            rhs.append(0.0)
    return np.array(rows), np.array(rhs), R


def boundary_rows(smoothness):
    return {"unsmooth": 0, "semismooth": 2, "smooth": 4}[smoothness]


# ----------------------------------------------------------------------------------------------
# Designs


def accel_distance(c, tau):
    """s_a = ∫₀^τ (τ − t) ü dt = τ² ∫₀¹ (1 − s) ü(sτ) ds: the distance of the acceleration stage."""
    x, w = npleg.leggauss(len(c) + 2)
    s = (x + 1) / 2
    return tau * tau * float((w / 2 * (1 - s) * npleg.legval(x, c)).sum())


def decel_distance(c, tau):
    """s_d of the deceleration stage −ü(t − t₀), entered at the velocity v = ∫₀^τ ü the stage
    reached: ∫₀^τ (v − ∫₀^t ü) dt = ∫₀^τ t ü dt = τ² ∫₀¹ s ü(sτ) ds. Not s_a (the paper's
    Eq. 24 takes s_d = s_a, true only for a symmetric ü); s_a + s_d = v τ for any ü."""
    x, w = npleg.leggauss(len(c) + 2)
    s = (x + 1) / 2
    return tau * tau * float((w / 2 * s * npleg.legval(x, c)).sum())


def finish(c, tau, lim, extra):
    amax, _, _ = max_abs_acc(c)
    if not (amax <= lim["max_acceleration"] * (1 + ACCEL_TOL)):
        return None, f"max |u''| = {amax:.6g} > a_max"
    sa = accel_distance(c, tau)
    sd = decel_distance(c, tau)
    sc = lim["distance"] - sa - sd
    if -1e-12 * lim["distance"] < sc < 0:
        sc = 0.0
    if sc < 0:
        return None, f"s_a + s_d = {sa + sd:.6g} > d"
    out = {
        "tau": tau,
        "coefficients": [float(v) for v in c],
        "max_abs_acceleration": amax,
        "accel_distance": sa,
        "cruise_time": sc / lim["max_velocity"],
        "manoeuvre_time": 2 * tau + sc / lim["max_velocity"],
    }
    out.update(extra)
    return out, None


def solve_minimal(tank, tau, smoothness, m, lim):
    E, f, _ = exact_rows(tank, tau, smoothness, m, lim["max_velocity"])
    try:
        c = np.linalg.solve(E, f)
    except np.linalg.LinAlgError:
        return None, "singular rows"
    return finish(c, tau, lim, {})


class EnergyDesigner:
    """min ∫ü² s.t. E c = f, |ü(s_k)| ≤ a_max on a dense grid; E, f are DPP parameters so the
    cvxpy problem is compiled once per design and re-solved for every τ candidate."""

    def __init__(self, m, rows, grid_points=1001):
        self.cp = cp
        self.m = m
        self.c = cp.Variable(m + 1)
        self.E = cp.Parameter((rows, m + 1))
        self.f = cp.Parameter(rows)
        self.a = cp.Parameter(nonneg=True)
        s = 0.5 * (1 - np.cos(np.pi * np.arange(grid_points) / (grid_points - 1)))
        self.s = s
        w = np.sqrt(1.0 / (2 * np.arange(m + 1) + 1))  # ∫₀¹ P̃_j P̃_k = δ_jk/(2j+1)
        self.obj = cp.sum_squares(cp.multiply(w, self.c))
        self.prob = self._problem(leg_values(s, m))

    def _problem(self, V):
        cp = self.cp
        cons = [self.E @ self.c == self.f, V @ self.c <= self.a, -(V @ self.c) <= self.a]
        return cp.Problem(cp.Minimize(self.obj), cons)

    def solve(self, tank, tau, smoothness, lim):
        cp = self.cp
        E, f, _ = exact_rows(tank, tau, smoothness, self.m, lim["max_velocity"])
        self.E.value, self.f.value, self.a.value = E, f, lim["max_acceleration"]
        prob, extra_s = self.prob, []
        for rounds in range(1, 61):
            try:
                prob.solve(solver=cp.CLARABEL, tol_gap_abs=1e-12, tol_gap_rel=1e-12,
                           tol_feas=1e-12, tol_ktratio=1e-10, max_iter=400)
            except cp.error.SolverError as e:
                return None, f"solver error {e}"
            if prob.status not in ("optimal", "optimal_inaccurate"):
                return None, f"cvxpy status {prob.status}"
            c = np.array(self.c.value)
            amax, _, cand = max_abs_acc(c)
            if amax <= lim["max_acceleration"] * (1 + 1e-12):
                break  # the exact maximum meets the bound: converged exchange
            bad = [(x + 1) / 2 for x in cand if abs(npleg.legval(x, c)) > lim["max_acceleration"]]
            extra_s += bad
            prob = self._problem(leg_values(np.concatenate([self.s, extra_s]), self.m))
        energy = tau * float((c * c / (2 * np.arange(self.m + 1) + 1)).sum())
        return finish(c, tau, lim, {"energy": energy, "exchange_rounds": rounds})


def tau_grid(grid, lo, hi):
    k0 = max(1, math.ceil(lo / grid - 1e-9))
    k1 = math.floor(hi / grid + 1e-9)
    return [round(k * grid, 12) for k in range(k0, k1 + 1)]


def design(tank, spec, lim):
    smooth = spec["smoothness"]
    extra = spec.get("extra_degrees", 0)
    obj = spec.get("objective")
    m = 2 * (tank.n + 1) + 1 + boundary_rows(smooth) + extra - 1
    if extra == 0:
        kind = "minimal"
        solve = lambda tau: solve_minimal(tank, tau, smooth, m, lim)
    elif obj is None or obj.get("kind") == "energy" and obj.get("measure") in (None, "acceleration"):
        kind = "energy"
        rows = 2 * (tank.n + 1) + 1 + boundary_rows(smooth)
        designer = EnergyDesigner(m, rows)
        solve = lambda tau: designer.solve(tank, tau, smooth, lim)
    else:
        return {"label": spec["label"], "status": "unsupported", "reason": f"objective {obj}"}
    base = {"label": spec["label"], "smoothness": smooth, "extra_degrees": extra, "kind": kind}
    tau = spec["tau"]
    if tau == "min":
        grid = spec.get("tau_grid") or 0.01
        last = None
        for t in tau_grid(grid, lim["max_velocity"] / lim["max_acceleration"],
                          lim["distance"] / lim["max_velocity"]):
            sol, why = solve(t)
            if sol is not None:
                break
            last = why
        else:
            return dict(base, status="infeasible", reason=last)
    else:
        sol, why = solve(float(tau))
        if sol is None:
            return dict(base, status="infeasible", reason=why)
    return dict(base, status="ok", **sol)


# ----------------------------------------------------------------------------------------------
# Simulation


def simulate(tank, c, tau, cruise, rtol, atol):
    """Accelerate (ü), cruise (0), decelerate (−ü); one solve_ivp per stage, state carried over."""
    x = np.zeros(2 * (tank.n + 1))
    acc = lambda t0, sign: (lambda t, y: tank.rhs_nonlinear(y, sign * npleg.legval(2 * (t - t0) / tau - 1, c)))
    stages = [(0.0, tau, acc(0.0, 1.0))]
    if cruise > 0:
        stages.append((tau, tau + cruise, lambda t, y: tank.rhs_nonlinear(y, 0.0)))
    stages.append((tau + cruise, 2 * tau + cruise, acc(tau + cruise, -1.0)))
    nfev = 0
    for t0, t1, f in stages:
        r = solve_ivp(f, (t0, t1), x, method="DOP853", rtol=rtol, atol=atol)
        assert r.success, r.message
        x = r.y[:, -1]
        nfev += r.nfev
    return x, nfev


def torb_pieces(lim):
    """TORB's constant pieces (t0, t1, ü): +a, coast, −a (psc's command::torb_steps)."""
    a, v, d = lim["max_acceleration"], lim["max_velocity"], lim["distance"]
    t1, tc = (v / a, d / v - v / a) if d >= v * v / a else (math.sqrt(d / a), 0.0)
    pieces = [(0.0, t1, a)]
    if tc > 0:
        pieces.append((t1, t1 + tc, 0.0))
    pieces.append((t1 + tc, 2 * t1 + tc, -a))
    return pieces


def simulate_torb(tank, lim, rtol, atol):
    x = np.zeros(2 * (tank.n + 1))
    for t0, t1, a in torb_pieces(lim):
        r = solve_ivp(lambda t, y, a=a: tank.rhs_nonlinear(y, a), (t0, t1), x,
                      method="DOP853", rtol=rtol, atol=atol)
        assert r.success, r.message
        x = r.y[:, -1]
    return x


def step_amplitude(tank, a_max):
    """Eq. 25 of the static deflection K⁻¹ B a_max at rest (psc's reference::step_amplitude)."""
    theta = np.linalg.solve(tank.K, tank.B * a_max)
    return tank.vib_amp(np.concatenate([theta, np.zeros_like(theta)]))


def factors(rng, points):
    """psc's robustness::factors: evenly spaced, nominal snapped to 0, rounded to 1e-12."""
    out = []
    for i in range(points):
        f = rng[0] + (rng[1] - rng[0]) * i / (points - 1)
        out.append(0.0 if abs(f) < 1e-12 else round(f * 1e12) / 1e12)
    return out


def perturbed_tank(plant_spec, simspec, depth_factor, cable_factor, zeta=None):
    """The simulation tank with depth h(1 + depth_factor), cable length l(1 + cable_factor) and
    liquid damping `zeta` (None: the simulation's)."""
    p = json.loads(json.dumps(plant_spec))
    p["liquid"]["depth"] *= 1.0 + depth_factor
    p["cable_length"] *= 1.0 + cable_factor
    return tank_from_spec(p, simspec.get("modes"), simspec.get("damping_ratio") if zeta is None else zeta)


def sweeps(prob, designs, rtol, atol):
    """Vib% of every ok design on every perturbed plant of `robustness`, TORB re-simulated on
    each plant; returns {label: {"depth": [[f, pct]...], "cable_length": [...], "grid": [[..]]}}."""
    rob = prob["robustness"]
    lim, simspec = prob["limits"], prob.get("simulation", {})
    ok = [d for d in designs if d["status"] == "ok"]
    units = []  # (key, depth factor, cable factor)
    for key in ("depth", "cable_length"):
        if key in rob:
            for f in factors(rob[key]["range"], rob[key]["points"]):
                units.append((key, f, 0.0) if key == "depth" else (key, 0.0, f))
    grid = rob.get("grid")
    if grid:
        dfs = factors(rob["depth"]["range"], grid["depth_points"])
        cfs = factors(rob["cable_length"]["range"], grid["cable_points"])
        units += [("grid", fd, fc) for fc in cfs for fd in dfs]
    out = {d["label"]: {} for d in ok}
    nsim = 0
    for key, fd, fc in units:
        tank = perturbed_tank(prob["plant"], simspec, fd, fc)
        torb = tank.vib_amp(simulate_torb(tank, lim, rtol, atol))
        step = step_amplitude(tank, lim["max_acceleration"])
        ref = torb if torb >= 1e-3 * step else step
        nsim += 1
        for d in ok:
            xT, _ = simulate(tank, np.array(d["coefficients"]), d["tau"], d["cruise_time"], rtol, atol)
            nsim += 1
            pct = 100.0 * tank.vib_amp(xT) / ref
            point = [fd if key == "depth" else fc, pct] if key != "grid" else [fd, fc, pct]
            out[d["label"]].setdefault(key, []).append(point)
    return out, nsim


def main(argv):
    t0 = time.perf_counter()
    path = argv[1]
    with open(path) as fh:
        prob = json.load(fh)
    lim = prob["limits"]
    simspec = prob.get("simulation", {})
    tank = tank_from_spec(prob["plant"])
    sim_tank = tank_from_spec(prob["plant"], simspec.get("modes"), simspec.get("damping_ratio"))
    rtol = simspec.get("rtol", 1e-10)
    atol = simspec.get("atol", 1e-12)
    out = {"name": prob["name"], "natural_frequencies": tank.wn.tolist(), "designs": []}
    t_design = t_sim = 0.0
    for spec in prob["designs"]:
        ta = time.perf_counter()
        d = design(tank, spec, lim)
        tb = time.perf_counter()
        t_design += tb - ta
        if d["status"] == "ok":
            d["coefficients_monomial_seconds"] = monomial_seconds(d["coefficients"], d["tau"])
            if "--no-sim" not in argv:
                xT, nfev = simulate(sim_tank, np.array(d["coefficients"]), d["tau"], d["cruise_time"], rtol, atol)
                d["vib_amp"] = sim_tank.vib_amp(xT)
                d["sim_nfev"] = nfev
        t_sim += time.perf_counter() - tb
        out["designs"].append(d)
    t_sweep = 0.0
    if "robustness" in prob and "--no-sim" not in argv and "--no-sweep" not in argv:
        ta = time.perf_counter()
        out["sweeps"], out["sweep_simulations"] = sweeps(prob, out["designs"], rtol, atol)
        t_sweep = time.perf_counter() - ta
    out["timing_s"] = {
        "imports": T_IMPORTED - T_START,
        "design": t_design,
        "simulation": t_sim,
        "sweeps": t_sweep,
        "compute": time.perf_counter() - t0,
    }
    json.dump(out, sys.stdout, indent=1)
    print()


def monomial_seconds(c, tau):
    """a_k of ü(t) = Σ a_k t^k, t in seconds (Eq. 5) — output only, for Table 3."""
    p = np.polynomial.Legendre(c, domain=[0, 1]).convert(kind=np.polynomial.Polynomial)
    return [float(v) / tau**k for k, v in enumerate(p.coef)]


if __name__ == "__main__":
    main(sys.argv)
