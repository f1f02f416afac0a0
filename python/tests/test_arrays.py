"""psc.solve's arrays, psc.run(out=), simulate's time grid, numpy in problem dicts, and the
misuse that used to pass silently (issues 20 and 24). Expected values come from a second
route: the result JSON, the CSV files the command line writes, closed forms."""

import csv
import io
import json
import math
import pathlib
import subprocess

import numpy as np
import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
PSC = ROOT / "target" / "release" / "psc"
TABLE3 = ROOT / "problems" / "paper-table3.json"
ROBUST_HW01 = ROOT / "problems" / "robust-vs-minimal-hw01.json"
MONTE_CARLO = ROOT / "problems" / "monte-carlo-hw01.json"
FRONTIER = ROOT / "problems" / "frontier-hw01.json"
FIGURE11 = ROOT / "problems" / "figure11-hw01.json"


def load(path):
    return json.loads(pathlib.Path(path).read_text())


def by_label(result, label):
    return next(d for d in result["designs"] if d["label"] == label)


def read_csv(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(cell):
    return float(cell) if cell != "" else math.nan


@pytest.fixture(scope="module")
def export_problem():
    """Table 3 with a 1 kHz export (T = 3.32 s on the grid) and one off the grid (333 Hz)."""
    p = load(TABLE3)
    p["name"] = "table3-export"
    p["export"] = {"rate_hz": 1000}
    p["designs"][1]["export"] = {"rate_hz": 333}
    return p


@pytest.fixture(scope="module")
def exported(export_problem, tmp_path_factory):
    out = tmp_path_factory.mktemp("export")
    return psc.solve(export_problem, out=out), out


# --- psc.solve: the same contract, arrays from the library's own run -----------------------


def test_solve_to_dict_is_run_and_to_json_is_run_json():
    r = psc.solve(TABLE3)
    assert r.to_json() == psc.run_json(TABLE3)
    assert r.to_dict() == psc.run(TABLE3)
    assert r.name == "paper-table3" and r.labels == [d["label"] for d in r.to_dict()["designs"]]
    for d in r.to_dict()["designs"]:
        c = r.coefficients[d["label"]]
        assert c.dtype == np.float64 and c.tolist() == d["basis_coefficients"]


def test_sweeps_and_grids_are_the_json_points():
    r = psc.solve(FIGURE11)
    j = r.to_dict()
    assert r.sweeps and r.grids, "the problem sweeps and has a grid"
    for d in j["designs"]:
        rob = d.get("robustness")
        if rob is None:
            continue
        for param in ("depth", "cable_length", "frequency"):
            if param in rob:
                a = r.sweeps[d["label"]][param]
                assert a.shape == (len(rob[param]["points"]), 2) and a.dtype == np.float64
                assert a.tolist() == rob[param]["points"]
        if "grid" in rob:
            g = r.grids[d["label"]]
            assert g["vib_pct"].shape == (len(g["cable_factors"]), len(g["depth_factors"]))
            assert g["vib_pct"].tolist() == rob["grid"]["vib_pct"]
    for b in j["baselines"]:
        if b.get("robustness"):
            key = b["label"] + " (shaper)"
            for param, s in b["robustness"].items():
                if isinstance(s, dict) and "points" in s:
                    assert r.sweeps[key][param].tolist() == s["points"]


def test_monte_carlo_samples_are_the_cli_csv(tmp_path):
    r = psc.solve(MONTE_CARLO)
    subprocess.run([PSC, "run", MONTE_CARLO, "--out", tmp_path], check=True, capture_output=True)
    rows = read_csv(tmp_path / f"{r.name}-monte-carlo.csv")
    mc = r.monte_carlo
    n = len(rows)
    assert mc["samples"].shape == (n, 3) and mc["columns"] == ["depth_factor", "cable_factor", "damping_ratio"]
    for j, col in enumerate(mc["columns"]):
        assert np.array_equal(mc["samples"][:, j], [number(x[col]) for x in rows], equal_nan=True)
    assert set(mc["vib_pct"]) == set(rows[0]) - {"sample", *mc["columns"]}
    j = r.to_dict()
    for key, v in mc["vib_pct"].items():
        assert v.shape == (n,)
        assert np.array_equal(v, [float(x[key]) for x in rows])
        # The statistics of the contract are those of these very samples.
        if not key.endswith(" (shaper)"):
            stats = by_label(j, key)["robustness"]["monte_carlo"]
            assert stats["max"] == v.max() and stats["mean"] == pytest.approx(v.mean(), rel=1e-12)
    assert psc.solve(TABLE3).monte_carlo is None


def test_frontier_points_are_the_json_points():
    r = psc.solve(FRONTIER)
    f = r.to_dict()["frontier"]
    cols = r.frontier_columns
    assert cols[:2] == ["tau_s", "manoeuvre_time_s"]
    for fam in f["families"]:
        a = r.frontier[fam["label"]]
        assert a.shape == (len(fam["points"]), len(cols))
        for row, p in zip(a, fam["points"]):
            assert row[0] == p["tau"]
            if "manoeuvre_time" in p:
                assert row[1] == p["manoeuvre_time"]
            w = p.get("widths", {})
            for name, key in (("depth_width", "depth"), ("cable_width", "cable_length"), ("frequency_width", "frequency")):
                x = row[cols.index(name)]
                assert (math.isnan(x) and key not in w) or x == w[key]
    assert psc.solve(TABLE3).frontier is None


def test_trajectories_are_the_export_files(exported):
    r, out = exported
    assert set(r.trajectories) == {d["label"] for d in r.to_dict()["designs"]}
    for d in r.to_dict()["designs"]:
        a = r.trajectories[d["label"]]
        path = out / f"{r.name}-{d['label']}-trajectory.csv"
        lines = path.read_text().splitlines()
        assert r.trajectory_columns == lines[0].split(",")
        want = np.array([[float(x) for x in line.split(",")] for line in lines[1:]])
        assert a.shape == want.shape and np.array_equal(a, want)
        # Time first; ends at T, at rest, at the distance (a second route: the result JSON).
        T = d["manoeuvre_time"]
        assert a[-1, 0] == pytest.approx(T, abs=1e-12)
        assert a[-1, 1] == pytest.approx(0.6, abs=1e-9) and abs(a[-1, 2]) < 1e-9
    assert len(r.trajectories["unsmooth"]) == 3321  # k/1000 Hz, k = 0..3320, T = 3.32 on the grid


def test_to_dataframe_tables(exported):
    pd = pytest.importorskip("pandas")
    r, out = exported
    df = r.to_dataframe()
    assert isinstance(df, pd.DataFrame)
    rows = read_csv(out / f"{r.name}.csv")
    assert list(df.columns) == list(rows[0]) and len(df) == len(rows)
    with pytest.raises(ValueError, match="has none"):
        r.to_dataframe("sweeps")
    with pytest.raises(ValueError, match="must be one of"):
        r.to_dataframe("nope")
    f = psc.solve(FRONTIER).to_dataframe("frontier")
    assert {"tau_s", "manoeuvre_time_s", "depth_width"} <= set(f.columns)


# --- psc.run(out=) writes what `psc run --out` writes --------------------------------------


def test_run_out_writes_what_the_cli_writes(export_problem, tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(export_problem))
    cli = subprocess.run(
        [PSC, "run", tmp_path / "p.json", "--out", tmp_path / "cli"], capture_output=True, check=True
    )
    assert b"ok" in cli.stderr
    r = psc.run(export_problem, out=tmp_path / "py")
    assert r == psc.run(export_problem)
    names = sorted(p.name for p in (tmp_path / "cli").iterdir())
    assert any(n.endswith("-trajectory.csv") for n in names)
    assert sorted(p.name for p in (tmp_path / "py").iterdir()) == names
    for n in names:
        assert (tmp_path / "py" / n).read_bytes() == (tmp_path / "cli" / n).read_bytes(), n


def test_cli_run_without_out_says_export_is_not_written(export_problem, tmp_path):
    (tmp_path / "p.json").write_text(json.dumps(export_problem))
    r = subprocess.run([PSC, "run", tmp_path / "p.json"], capture_output=True, check=True)
    assert b"--out" in r.stderr and b"export" in r.stderr
    assert json.loads(r.stdout) == psc.run(export_problem)
    quiet = subprocess.run([PSC, "run", TABLE3], capture_output=True, check=True)
    assert quiet.stderr == b""


# --- simulate: time first, always T, on past T ---------------------------------------------


def test_simulate_includes_T_and_runs_past_it():
    p = load(TABLE3)
    p["designs"] = [{"label": "smooth", "smoothness": "smooth", "tau": 1.5123}]
    d = psc.design(p, "smooth")
    T = d.manoeuvre_time
    assert abs(T * 1000 - round(T * 1000)) > 1e-6, "T must be off the 1 ms grid for this test"
    s = d.simulate(dt=1e-3)
    assert s["t"][-1] == T and s["t"][-2] < T and np.all(np.diff(s["t"]) > 0)
    assert s["x"].shape == (len(s["t"]), 4) and s["q"].shape == (len(s["t"]), 1)
    # Past T: the same samples up to T, then free motion at rest to t_end.
    on = d.simulate(dt=1e-3, t_end=T + 2.0)
    k = len(s["t"])
    assert np.array_equal(on["t"][:k], s["t"]) and on["t"][-1] == T + 2.0
    assert np.allclose(on["x"][:k], s["x"], rtol=0, atol=1e-12)
    assert np.all(np.diff(on["t"]) > 0)
    # The residual after T is a free vibration: its energy-like amplitude stays what it is at T
    # (the result's vib_amp on the design plant is measured there; here only boundedness).
    assert np.max(np.abs(on["theta"][k:])) <= 10 * np.max(np.abs(s["theta"])) + 1e-12
    with pytest.raises(ValueError, match="t_end"):
        d.simulate(t_end=T - 0.1)


# --- numpy in problem dicts, batch of a dict, misuse ----------------------------------------


def test_numpy_scalars_and_arrays_in_a_problem_dict():
    p = load(ROBUST_HW01)
    plain = psc.run_json(p)
    q = load(ROBUST_HW01)
    q["plant"]["modes"] = np.int64(q["plant"]["modes"])
    q["limits"]["distance"] = np.float64(q["limits"]["distance"])
    q["robustness"]["depth"]["range"] = np.array(q["robustness"]["depth"]["range"])
    assert psc.run_json(q) == plain
    q["plant"]["modes"] = object()
    with pytest.raises(TypeError, match="not JSON serializable"):
        psc.run(q)


def test_batch_refuses_a_problem_dict(tmp_path):
    with pytest.raises(TypeError, match="psc.run"):
        psc.batch(load(TABLE3), tmp_path / "out")
    with pytest.raises(TypeError, match="psc.run"):
        psc.batch(TABLE3.read_text(), tmp_path / "out")
    assert not (tmp_path / "out").exists()


def test_nan_in_nan_out_and_none_is_a_type_error():
    d = psc.design(TABLE3, "unsmooth")
    for f in (d.acceleration, d.velocity, d.position):
        assert np.isnan(f(np.nan))
        out = f([0.0, np.nan, 1.0])
        assert np.isnan(out[1]) and np.isfinite(out[[0, 2]]).all()
        with pytest.raises(TypeError):
            f(None)
    assert d.position(10.0) == pytest.approx(0.6, abs=1e-12)


def test_a_problem_text_over_the_file_cap_is_refused():
    p = load(TABLE3)
    p["description"] = "x" * (4 << 20)
    with pytest.raises(psc.InputError) as e:
        psc.run(p)
    assert e.value.path == "(problem)" and "4194304" in str(e.value)
    with pytest.raises(psc.InputError):
        psc.run(json.dumps(p))


# --- result= must belong to the problem ------------------------------------------------------


def test_result_of_another_problem_is_refused():
    mine = psc.run(TABLE3)
    other_p = load(TABLE3)
    other_p["name"] = "other"
    other_p["plant"]["cable_length"] = 0.5
    other = psc.run(other_p)
    with pytest.raises(psc.InputError) as e:
        psc.design(TABLE3, "unsmooth", result=other)
    assert e.value.path == "result.name"
    other["name"] = "paper-table3"
    with pytest.raises(psc.InputError) as e:
        psc.design(TABLE3, "unsmooth", result=other)
    assert e.value.path == "result.plant.natural_frequencies"
    # Its own result is accepted and gives the computed design.
    d = psc.design(TABLE3, "unsmooth", result=mine)
    assert d.position(d.manoeuvre_time) == pytest.approx(0.6, abs=1e-12)


@pytest.mark.parametrize("tau", [math.nan, 0.0, -1.0, math.inf, 100.0, "1.6"])
def test_result_tau_is_validated(tau):
    r = psc.run(TABLE3)
    i = next(i for i, d in enumerate(r["designs"]) if d["label"] == "unsmooth")
    r["designs"][i]["tau"] = tau
    with pytest.raises(psc.InputError) as e:
        psc.design(TABLE3, "unsmooth", result=r)
    assert e.value.path == f"result.designs[{i}].tau"


def test_result_coefficients_and_cruise_time_are_validated():
    r = psc.run(TABLE3)
    r["designs"][0]["cruise_time"] = -1.0
    with pytest.raises(psc.InputError, match="cruise_time"):
        psc.design(TABLE3, r["designs"][0]["label"], result=r)
    r = psc.run(TABLE3)
    r["designs"][0]["basis_coefficients"][0] = math.nan
    with pytest.raises(psc.InputError, match="basis_coefficients"):
        psc.design(TABLE3, r["designs"][0]["label"], result=r)


# --- Design.sweep: a problem file's bounds, and no panic escapes ------------------------------


@pytest.mark.parametrize(
    "parameter, factors",
    [("frequency", [1e8]), ("depth", [1e300]), ("depth", [100.0]), ("depth", [-0.96]), ("cable_length", [np.nan])],
)
def test_sweep_factors_have_the_problem_file_bounds(parameter, factors):
    d = psc.design(ROBUST_HW01, "minimal")
    with pytest.raises(psc.InputError) as e:
        d.sweep(parameter, factors)
    assert e.value.path == "factors[0]"


def test_sweep_depth_must_stay_below_the_container_height():
    p = load(ROBUST_HW01)
    p["plant"]["liquid"]["depth"] = 0.2  # h/W = 0.8 in a 0.5 m tall container
    del p["robustness"]
    depth, height = p["plant"]["liquid"]["depth"], p["plant"]["container"]["height"]
    f = height / depth - 1.0  # the depth would reach the container's rim
    assert f <= 3.0, "the factor itself is inside a sweep's bounds"
    d = psc.design(p, "minimal")
    with pytest.raises(psc.InputError, match="container.height") as e:
        d.sweep("depth", [0.0, f])
    assert e.value.path == "factors[1]"
    ok = d.sweep("depth", [0.0, 0.5 * f])
    assert np.isfinite(ok).all()


def test_internal_error_is_an_exception():
    assert issubclass(psc.InternalError, Exception)


# --- Design.simulate: a problem file's output step, and bounded output ---------------------


@pytest.mark.parametrize("dt", [0.0, -0.01, math.nan, math.inf, 1e-9, 2.0])
def test_simulate_dt_has_the_problem_file_bounds(dt):
    d = psc.design(TABLE3, "unsmooth")
    with pytest.raises(psc.InputError) as e:
        d.simulate(dt=dt)
    assert e.value.path == "dt"


def test_simulate_output_is_bounded_like_an_export():
    d = psc.design(TABLE3, "unsmooth")
    T = d.manoeuvre_time
    # 1e6 outputs is the cap (an export's rows): dt = 1e-6 s over T > 1 s is more.
    assert T > 1.0
    with pytest.raises(psc.InputError, match="at most 1e6") as e:
        d.simulate(dt=1e-6)
    assert e.value.path == "t_end"
    with pytest.raises(psc.InputError) as e:
        d.simulate(dt=1.0, t_end=2e6)
    assert e.value.path == "t_end"
    # Just under the cap is simulated: outputs on the dt grid, the last exactly at T.
    dt = T / (1e6 - 10)
    s = d.simulate(dt=dt, nonlinear=False)
    t = s["t"]
    assert t[0] == 0.0 and t[-1] == T and abs(len(t) - (1e6 - 9)) <= 1
    assert np.diff(t).max() <= dt * (1 + 1e-9) and np.isfinite(s["x"]).all()


@pytest.mark.parametrize(
    "result, path",
    [
        ({}, "result.designs"),
        ([], "result.designs"),
        ({"designs": 3}, "result.designs"),
        ({"designs": [{"tau": 1.0}]}, "result.designs[0].label"),
        ({"designs": [{"label": 7}]}, "result.designs[0].label"),
        ({"designs": ["unsmooth"]}, "result.designs[0].label"),
    ],
)
def test_result_of_the_wrong_shape_is_an_input_error(result, path):
    with pytest.raises(psc.InputError) as e:
        psc.design(TABLE3, "unsmooth", result=result)
    assert e.value.path == path
