"""The Python front of psc: the same numbers and the same JSON as the command line."""

import json
import pathlib
import shutil
import subprocess

import numpy as np
import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
TABLE3 = ROOT / "problems" / "paper-table3.json"
TABLE4_N3 = ROOT / "problems" / "paper-table4-n3.json"
ROBUST_HW01 = ROOT / "problems" / "robust-vs-minimal-hw01.json"


def by_label(result, label):
    return next(d for d in result["designs"] if d["label"] == label)


@pytest.fixture(scope="module")
def table3():
    return psc.run(TABLE3)


@pytest.fixture(scope="module")
def robust_hw01_text():
    return psc.run_json(str(ROBUST_HW01))


# --- the result contract ------------------------------------------------------------------


def test_table3_unsmooth_coefficients(table3):
    d = by_label(table3, "unsmooth")
    assert d["status"] == "ok"
    assert d["manoeuvre_time"] == pytest.approx(3.32, abs=1e-9)
    a = d["coefficients"]
    assert len(a) == 5
    assert a[0] == pytest.approx(0.8596, abs=5e-5)
    assert a[4] == pytest.approx(8.769, abs=2e-3)


def test_table4_n3_feasible_range():
    r = psc.run(TABLE4_N3)
    assert by_label(r, "unsmooth-min")["feasible_range"] == [3.26, 4.0]
    assert by_label(r, "semismooth-min")["feasible_range"] == [3.28, 3.94]
    assert by_label(r, "smooth-min")["feasible_range"] == [3.35, 4.0]


def test_robust_vs_minimal_hw01(robust_hw01_text):
    r = json.loads(robust_hw01_text)
    minimal = by_label(r, "minimal")["robustness"]["depth"]["width"]
    minimax = by_label(r, "minimax")["robustness"]["depth"]["width"]
    assert minimax > minimal
    assert minimal == pytest.approx(0.070, abs=5e-4)
    # 0.218 before issue 19's cruise fix (T 3.5935 s, now τ + d/v_f = 3.6 s)
    assert minimax == pytest.approx(0.216, abs=5e-4)


@pytest.mark.parametrize("name", ["paper-table3", "paper-table4-n3", "frontier-hw02", "monte-carlo-hw01"])
def test_run_json_is_the_committed_cli_output(name):
    # results/<name>.json was written by the psc command line (`psc batch problems --out results`).
    text = psc.run_json(ROOT / "problems" / f"{name}.json")
    assert text == (ROOT / "results" / f"{name}.json").read_text()


def test_run_json_robust_is_the_committed_cli_output(robust_hw01_text):
    assert robust_hw01_text == (ROOT / "results" / "robust-vs-minimal-hw01.json").read_text()


def test_run_json_is_the_cli_stdout():
    exe = ROOT / "target" / "release" / "psc"
    if not exe.is_file():
        pytest.skip(f"{exe} not built (cargo build --release); compared with results/ instead")
    cli = subprocess.run([str(exe), "run", str(TABLE3)], capture_output=True, check=True).stdout
    assert psc.run_json(TABLE3).encode() == cli


def test_run_accepts_dict_json_text_and_pathlike(table3):
    text = TABLE3.read_text()
    assert psc.run(json.loads(text)) == table3
    assert psc.run(text) == table3
    assert psc.run(str(TABLE3)) == table3
    assert psc.run(TABLE3) == table3


def test_threads_do_not_change_results():
    one = psc.run_json(TABLE3, threads=1)
    two = psc.run_json(TABLE3, threads=2)
    assert one == two
    with pytest.raises(ValueError):
        psc.run(TABLE3, threads=0)


def test_infeasible_design_is_a_result_not_an_exception():
    p = json.loads(TABLE3.read_text())
    p["designs"] = [{"label": "too-short", "smoothness": "smooth", "tau": 0.3}]
    d = psc.run(p)["designs"][0]
    assert d["status"] == "infeasible" and d["reason"]
    des = psc.design(p, "too-short")
    assert not des.feasible and des.status == "infeasible"
    with pytest.raises(ValueError):
        des.acceleration([0.1])


# --- errors ---------------------------------------------------------------------------------


def test_input_error_carries_the_path():
    p = json.loads(TABLE3.read_text())
    p["plant"]["liquid"]["depth"] = -1.0
    with pytest.raises(psc.InputError) as e:
        psc.run(p)
    err = e.value
    assert isinstance(err, ValueError)
    assert err.path == "plant.liquid.depth"
    assert err.value == "-1.0" or float(err.value) == -1.0
    assert err.allowed
    assert str(err) == f"{err.path} = {err.value}: {err.allowed}"
    assert err.file is None


def test_input_error_from_a_file_names_it(tmp_path):
    bad = tmp_path / "bad.json"
    bad.write_text('{"name": "bad", "plant": 3}')
    with pytest.raises(psc.InputError) as e:
        psc.run(bad)
    assert e.value.path == "plant"
    assert e.value.file == str(bad)
    with pytest.raises(psc.InputError) as e:
        psc.run(tmp_path / "missing.json")
    assert e.value.path == "(file)"


def test_input_error_message_is_the_cli_message(tmp_path):
    exe = ROOT / "target" / "release" / "psc"
    if not exe.is_file():
        pytest.skip(f"{exe} not built (cargo build --release)")
    bad = tmp_path / "bad.json"
    p = json.loads(TABLE3.read_text())
    p["limits"]["max_velocity"] = "fast"
    bad.write_text(json.dumps(p))
    cli = subprocess.run([str(exe), "run", str(bad)], capture_output=True, text=True)
    assert cli.returncode == 2
    with pytest.raises(psc.InputError) as e:
        psc.run(bad)
    assert cli.stderr == f"{bad}: bad input\n  {e.value}\n"


def test_wrong_argument_types():
    with pytest.raises(TypeError):
        psc.run(3.5)
    with pytest.raises(psc.InputError) as e:
        psc.design(TABLE3, "no-such-label")
    assert "unsmooth" in e.value.allowed
    assert issubclass(psc.InternalError, RuntimeError)
    assert issubclass(psc.BatchError, ValueError)
    # A failed simulation has its own class, still caught as bad input (as before it had one).
    assert issubclass(psc.SimulationError, psc.InputError)
    assert not issubclass(psc.SimulationError, psc.InternalError)


# --- designs as functions -------------------------------------------------------------------


@pytest.fixture(scope="module")
def unsmooth(table3):
    return psc.design(TABLE3, "unsmooth", result=table3)


def test_design_from_result_equals_design_computed(table3, unsmooth):
    fresh = psc.design(TABLE3, "unsmooth")
    t = np.linspace(0.0, 3.5, 71)
    assert np.array_equal(fresh.acceleration(t), unsmooth.acceleration(t))
    assert fresh.result["coefficients"] == by_label(table3, "unsmooth")["coefficients"]
    assert fresh.manoeuvre_time == pytest.approx(3.32, abs=1e-9)


def test_design_arrays_shapes_and_dtypes(unsmooth):
    for f in (unsmooth.acceleration, unsmooth.velocity, unsmooth.position):
        for t in (np.linspace(0, 3, 7), np.zeros((2, 3)), [0.1, 0.2], 0.5, np.arange(4)):
            out = f(t)
            assert isinstance(out, np.ndarray) and out.dtype == np.float64
            assert out.shape == np.shape(t)


def test_design_profile(unsmooth, table3):
    d = by_label(table3, "unsmooth")
    T, tau = unsmooth.manoeuvre_time, d["tau"]
    a = d["coefficients"]
    t = np.linspace(0.0, tau, 11)[:-1]
    assert np.allclose(unsmooth.acceleration(t), np.polyval(a[::-1], t), atol=1e-9)
    # Rest to rest: the distance at T, at rest after, cruise at v_f.
    assert unsmooth.velocity([0.0, T, T + 1])[[0, 1, 2]] == pytest.approx([0, 0, 0], abs=1e-12)
    assert unsmooth.velocity(tau + 0.5 * d["cruise_time"]) == pytest.approx(0.3, abs=1e-12)
    assert unsmooth.position([0.0, T, T + 1]) == pytest.approx([0, 0.6, 0.6], abs=1e-12)
    # Position is the integral of velocity (trapezoid on a fine grid).
    ts = np.linspace(0, T, 20001)
    v = unsmooth.velocity(ts)
    assert np.sum((v[1:] + v[:-1]) / 2 * np.diff(ts)) == pytest.approx(0.6, abs=1e-8)


def test_simulate(unsmooth, table3):
    s = unsmooth.simulate()
    n = len(s["t"])
    assert n == int(3.32 / 0.01 + 1e-9) + 1
    for k in ("t", "theta", "q_sum"):
        assert s[k].shape == (n,) and s[k].dtype == np.float64
    assert s["q"].shape == (n, 1) and s["x"].shape == (n, 4)  # time first
    assert np.array_equal(s["q_sum"], s["q"].sum(axis=1))
    assert np.array_equal(s["q"], s["x"][:, 1:2]) and np.array_equal(s["theta"], s["x"][:, 0])
    # The result's peak surface elevation and Q come from this very simulation.
    m = by_label(table3, "unsmooth")["metrics"]
    assert np.max(np.abs(s["q_sum"])) * 1e3 == pytest.approx(m["peak_surface_mm"], rel=1e-12)
    assert np.sqrt(np.mean(s["q_sum"] ** 2)) * 1e3 == pytest.approx(m["q_rms_mm"], rel=1e-12)
    lin = unsmooth.simulate(dt=0.02, nonlinear=False)
    assert len(lin["t"]) == int(3.32 / 0.02 + 1e-9) + 1
    with pytest.raises(ValueError):
        unsmooth.simulate(dt=0.0)


def test_sweep_matches_the_robustness_block(robust_hw01_text):
    r = json.loads(robust_hw01_text)
    points = np.array(by_label(r, "minimal")["robustness"]["depth"]["points"])
    f = points[::10, 0]
    vib = psc.sweep(ROBUST_HW01, "minimal", "depth", np.linspace(-0.3, 0.3, 7))
    assert vib.dtype == np.float64 and vib.shape == (7,)
    assert np.allclose(vib, points[::10, 1], rtol=1e-9, atol=1e-12)
    # Factors in any order and spacing: the same values point by point.
    odd = psc.design(ROBUST_HW01, "minimal").sweep("depth", f[[3, 0, 5]])
    assert np.allclose(odd, points[::10, 1][[3, 0, 5]], rtol=1e-9, atol=1e-12)
    with pytest.raises(ValueError):
        psc.sweep(ROBUST_HW01, "minimal", "mass", [0.1])
    with pytest.raises(ValueError):
        psc.sweep(ROBUST_HW01, "minimal", "depth", [-1.5])


def test_gil_is_released(robust_hw01_text):
    # While psc computes in one thread, Python code keeps running in another. The main loop
    # records when it ran; with the GIL held no tick could fall strictly inside the call
    # (at most one, between the worker's clock read and its entry into Rust). Counting ticks
    # inside the call, not ticks in all, keeps the test independent of how fast psc is.
    import threading
    import time

    out = {}

    def work():
        out["start"] = time.perf_counter()
        out["text"] = psc.run_json(ROBUST_HW01)
        out["end"] = time.perf_counter()

    worker = threading.Thread(target=work)
    ticks = []
    worker.start()
    while worker.is_alive():
        ticks.append(time.perf_counter())
        threading.Event().wait(0.001)
    worker.join()
    assert out["text"] == robust_hw01_text
    inside = [t for t in ticks if out["start"] < t < out["end"]]
    assert len(inside) >= 2, (len(inside), out["end"] - out["start"])


# --- batch, shard, merge --------------------------------------------------------------------


def test_batch_writes_what_the_cli_writes(tmp_path):
    files = [TABLE3, TABLE4_N3]
    s = psc.batch(files, tmp_path / "out", threads=2)
    assert (s["total"], s["ok"], s["bad_input"], s["internal"]) == (2, 2, 0, 0)
    assert [f["file"] for f in s["files"]] == ["paper-table3.json", "paper-table4-n3.json"]
    assert all(f["status"] == "ok" and f["error"] is None for f in s["files"])
    assert "SUMMARY.md" in s["written"] and "MANIFEST.txt" in s["written"]
    for name in ("paper-table3.json", "paper-table4-n3.json", "paper-table3.md"):
        assert (tmp_path / "out" / name).read_bytes() == (ROOT / "results" / name).read_bytes()


def test_batch_reports_bad_files_and_refuses_collisions(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    shutil.copy(TABLE3, inputs / "a.json")
    (inputs / "b.json").write_text("{")
    s = psc.batch(inputs, tmp_path / "out")
    assert (s["total"], s["ok"], s["bad_input"]) == (2, 1, 1)
    assert s["files"][1]["status"] == "bad_input" and s["files"][1]["error"]
    shutil.copy(TABLE3, inputs / "b.json")
    with pytest.raises(psc.BatchError, match="would both write"):
        psc.batch(inputs, tmp_path / "out2")
    assert not (tmp_path / "out2").exists()
    with pytest.raises(psc.BatchError):
        psc.batch([tmp_path / "nothing-here"], tmp_path / "out3")


def test_batch_keeps_the_path_of_a_bad_input(tmp_path):
    inputs = tmp_path / "in"
    inputs.mkdir()
    problem = json.loads(TABLE3.read_text())
    shutil.copy(TABLE3, inputs / "a.json")
    problem["name"] = "b"
    problem["limits"]["distance"] = -0.6
    (inputs / "b.json").write_text(json.dumps(problem))
    s = psc.batch(inputs, tmp_path / "out")
    ok, bad = s["files"]
    assert (ok["status"], ok["error"], ok["error_path"]) == ("ok", None, None)
    assert (bad["status"], bad["error_path"]) == ("bad_input", "limits.distance")
    with pytest.raises(psc.InputError) as e:
        psc.run(problem)
    assert bad["error"] == str(e.value) and e.value.path == bad["error_path"]


def test_shards_merge_to_the_unsharded_batch(tmp_path):
    files = [TABLE3, TABLE4_N3]
    whole = psc.batch(files, tmp_path / "whole")
    for k in (1, 2):
        s = psc.batch(files, tmp_path / f"s{k}", shard=f"{k}/2")
        assert s["written"] == [f"SHARD-{k}-of-2.json"]
    m = psc.merge([tmp_path / "s1", tmp_path / "s2"], tmp_path / "merged")
    assert m["ok"] == whole["ok"] == 2
    for name in whole["written"]:
        assert (tmp_path / "merged" / name).read_bytes() == (tmp_path / "whole" / name).read_bytes()
    with pytest.raises(psc.BatchError):
        psc.merge([tmp_path / "s1"], tmp_path / "incomplete")
    with pytest.raises(ValueError):
        psc.batch(files, tmp_path / "x", shard="3/2")


def test_help_explains_the_contract():
    doc = psc.run.__doc__
    assert "psc run" in doc and "InputError" in doc and "infeasible" in doc
    assert psc.Design.simulate.__doc__ and psc.batch.__doc__ and psc.merge.__doc__
