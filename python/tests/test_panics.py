"""No panic inside psc escapes as pyo3's PanicException (a BaseException, which `except
Exception` misses): every entry point of the binding, and the worker thread of every computing
call, raise psc.InternalError. The panics are provoked by the binding's test hook, the
environment variable PSC_TEST_PANIC (an entry point's Python name, or 'worker'), which only
these tests set."""

import pathlib
import re

import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
TABLE3 = ROOT / "problems" / "paper-table3.json"
DECAY = ROOT / "problems" / "records" / "two-mode-decay.csv"


@pytest.fixture(scope="module")
def made():
    return psc.design(TABLE3, "unsmooth"), psc.solve(TABLE3)


def entry_points(made, out):
    """Every entry point of the binding, by its Python name, as a call."""
    d, r = made
    return {
        "run": lambda: psc.run(TABLE3),
        "run_json": lambda: psc.run_json(TABLE3),
        "solve": lambda: psc.solve(TABLE3),
        "batch": lambda: psc.batch(TABLE3, out),
        "merge": lambda: psc.merge(out, out / "merged"),
        "design": lambda: psc.design(TABLE3, "unsmooth"),
        "sweep": lambda: psc.sweep(TABLE3, "unsmooth", "cable_length", [0.1]),
        "identify": lambda: psc.identify(DECAY),
        "Design.label": lambda: d.label,
        "Design.status": lambda: d.status,
        "Design.feasible": lambda: d.feasible,
        "Design.manoeuvre_time": lambda: d.manoeuvre_time,
        "Design.result": lambda: d.result,
        "Design.acceleration": lambda: d.acceleration(0.5),
        "Design.velocity": lambda: d.velocity(0.5),
        "Design.position": lambda: d.position(0.5),
        "Design.simulate": lambda: d.simulate(),
        "Design.sweep": lambda: d.sweep("cable_length", [0.1]),
        "Design.__repr__": lambda: repr(d),
        "Result.name": lambda: r.name,
        "Result.labels": lambda: r.labels,
        "Result.to_dict": lambda: r.to_dict(),
        "Result.to_json": lambda: r.to_json(),
        "Result.coefficients": lambda: r.coefficients,
        "Result.sweeps": lambda: r.sweeps,
        "Result.grids": lambda: r.grids,
        "Result.monte_carlo": lambda: r.monte_carlo,
        "Result.frontier": lambda: r.frontier,
        "Result.frontier_columns": lambda: r.frontier_columns,
        "Result.trajectories": lambda: r.trajectories,
        "Result.trajectory_columns": lambda: r.trajectory_columns,
        "Result.to_dataframe": lambda: r.to_dataframe(),
        "Result.__repr__": lambda: repr(r),
    }


def test_the_list_is_every_entry_point(made, tmp_path):
    functions = {n for n in dir(psc) if callable(getattr(psc, n)) and not isinstance(getattr(psc, n), type)}
    methods = {
        f"{cls}.{n}"
        for cls in ("Design", "Result")
        for n in dir(getattr(psc, cls))
        if not n.startswith("_") or n == "__repr__"
    }
    assert set(entry_points(made, tmp_path)) == functions | methods


def test_a_panic_in_any_entry_point_is_an_internal_error(made, tmp_path, monkeypatch):
    calls = entry_points(made, tmp_path / "out")
    for name, call in calls.items():
        monkeypatch.setenv("PSC_TEST_PANIC", name)
        caught = None
        try:
            call()
        except Exception as e:  # PanicException is no Exception: it would fly past
            caught = e
        assert isinstance(caught, psc.InternalError), name
        assert re.search(f"deliberate panic in {re.escape(name)}$", str(caught)), str(caught)
        assert "a bug in psc" in str(caught)
    assert not (tmp_path / "out").exists()
    # Without the hook each works again (the hook is the only panic here).
    monkeypatch.delenv("PSC_TEST_PANIC")
    d, r = made
    assert d.position(d.manoeuvre_time) == pytest.approx(0.6, abs=1e-12)
    assert r.labels == [x["label"] for x in psc.run(TABLE3)["designs"]]


@pytest.mark.parametrize("call", ["run", "design", "Design.position", "Design.simulate", "batch"])
def test_a_panic_on_the_worker_thread_is_an_internal_error(made, tmp_path, monkeypatch, call):
    monkeypatch.setenv("PSC_TEST_PANIC", "worker")
    with pytest.raises(psc.InternalError, match="deliberate panic in worker"):
        entry_points(made, tmp_path / "out")[call]()
    assert not (tmp_path / "out").exists()
