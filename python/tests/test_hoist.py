"""Design.simulate on a hoisting plant exposes the cable length l(t) (issue 22): l(0) = l0,
l(T) = l_end, the smooth quintic in between (written out here), constant after T; a plant
that does not hoist has no such key."""

import numpy as np
import psc


def pendulum(hoist=None):
    plant = {"kind": "pendulum", "cable_length": 0.3}
    if hoist is not None:
        plant["hoist"] = hoist
    return {
        "name": "hoist-l-of-t",
        "plant": plant,
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "smooth", "smoothness": "smooth", "tau": "min"}],
    }


def test_simulate_exposes_the_cable_length_of_a_smooth_lowering():
    d = psc.design(pendulum({"to": 0.6}), "smooth")
    T = d.manoeuvre_time
    s = d.simulate(dt=1e-3, t_end=T + 0.5)
    t, l = s["t"], s["cable_length"]
    assert l.shape == t.shape
    assert l[0] == 0.3
    k = int(np.searchsorted(t, T))
    assert t[k] == T and l[k] == 0.6
    # Monotone for a lowering, strictly inside the manoeuvre, then at rest at l_end.
    assert np.all(np.diff(l) >= 0) and np.all(np.diff(l[: k + 1]) > 0)
    assert np.all(l[k:] == 0.6)
    # The smooth shape 10σ³ − 15σ⁴ + 6σ⁵, σ = t/T, over the manoeuvre.
    sigma = t[: k + 1] / T
    want = 0.3 + 0.3 * (10 * sigma**3 - 15 * sigma**4 + 6 * sigma**5)
    assert np.max(np.abs(l[: k + 1] - want)) < 1e-14


def test_a_raising_window_and_no_hoist():
    d = psc.design(pendulum({"to": 0.2, "start": 0.25, "duration": 0.5, "shape": "linear"}), "smooth")
    T = d.manoeuvre_time
    s = d.simulate(dt=1e-3)
    t, l = s["t"], s["cable_length"]
    assert l[0] == 0.3 and l[-1] == 0.2 and t[-1] == T
    assert np.all(np.diff(l) <= 0)
    mid = (t > 0.3 * T) & (t < 0.7 * T)
    assert np.allclose(l[mid], 0.3 - 0.1 * (t[mid] / T - 0.25) / 0.5, rtol=0, atol=1e-14)
    assert np.all(l[t <= 0.25 * T] == 0.3)
    # Without a hoist (or with one to the cable's own length) there is no cable_length key.
    for p in (pendulum(), pendulum({"to": 0.3})):
        assert "cable_length" not in psc.design(p, "smooth").simulate()


def test_the_export_of_a_hoisting_plant_has_the_cable_length(tmp_path):
    p = pendulum({"to": 0.6})
    p["export"] = {"rate_hz": 200}
    r = psc.solve(p, out=tmp_path)
    assert r.trajectory_columns == ["t_s", "u_m", "u_dot_m_per_s", "u_ddot_m_per_s2", "theta_rad", "cable_length_m"]
    a = r.trajectories["smooth"]
    T = psc.design(p, "smooth").manoeuvre_time
    assert a[0, -1] == 0.3 and a[-1, -1] == 0.6 and abs(a[-1, 0] - T) < 1e-12
    sigma = a[:, 0] / T
    assert np.max(np.abs(a[:, -1] - (0.3 + 0.3 * (10 * sigma**3 - 15 * sigma**4 + 6 * sigma**5)))) < 1e-14
    # The file holds the same rows (as text).
    header = (tmp_path / "hoist-l-of-t-smooth-trajectory.csv").read_text().splitlines()[0]
    assert header.endswith(",cable_length_m")


def test_monte_carlo_and_frontier_arrays_carry_the_hoist_end(tmp_path):
    """A drawn hoist end is the fourth column of `monte_carlo['samples']`, equal to the Monte
    Carlo CSV's `hoist_end_factor`; the frontier arrays' last column is the hoist-end width of
    the JSON's points."""
    import csv
    import math

    p = pendulum({"to": 0.6})
    p["robustness"] = {
        "hoist_end": {"range": [-0.2, 0.2], "points": 5},
        "monte_carlo": {"samples": 20, "seed": 3, "hoist_end": {"uniform": 0.2}},
    }
    p["frontier"] = {"tau": {"range": [1.1, 1.3], "points": 3}}
    r = psc.solve(p, out=tmp_path)
    mc = r.monte_carlo
    assert mc["columns"] == ["depth_factor", "cable_factor", "damping_ratio", "hoist_end_factor"]
    assert mc["samples"].shape == (20, 4)
    with open(tmp_path / "hoist-l-of-t-monte-carlo.csv") as f:
        rows = list(csv.DictReader(f))
    assert [float(x["hoist_end_factor"]) for x in rows] == list(mc["samples"][:, 3])
    assert np.all(np.abs(mc["samples"][:, 3]) <= 0.2)
    cols = r.frontier_columns
    assert cols[-1] == "hoist_end_width"
    for fam in r.to_dict()["frontier"]["families"]:
        a = r.frontier[fam["label"]]
        for row, point in zip(a, fam["points"]):
            w = point.get("widths", {})
            assert (math.isnan(row[-1]) and "hoist_end" not in w) or row[-1] == w["hoist_end"]
