"""The examples in python/examples run and say what they claim: the sharded route merges into
exactly what an unsharded batch writes (and what results/ holds), and the study notebook
executes from top to bottom (its cells assert their own cross-checks)."""

import importlib.util
import pathlib

import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "python" / "examples"
FILES = [ROOT / "problems" / "paper-table3.json", ROOT / "problems" / "paper-table4-n3.json"]


def load_example(name):
    spec = importlib.util.spec_from_file_location(name, EXAMPLES / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_sharded_batch_merges_into_the_unsharded_batch(tmp_path):
    example = load_example("sharded_batch")
    merged = example.sharded_batch(FILES, tmp_path / "merged", shards=3, workers=3)
    whole = psc.batch(FILES, tmp_path / "whole")
    assert merged["ok"] == whole["ok"] == 2
    assert sorted(merged["written"]) == sorted(whole["written"])
    for name in whole["written"]:
        got = (tmp_path / "merged" / name).read_bytes()
        assert got == (tmp_path / "whole" / name).read_bytes(), name
        if name.startswith("paper-"):
            assert got == (ROOT / "results" / name).read_bytes(), name


def test_study_notebook_executes(tmp_path, monkeypatch):
    nbformat = pytest.importorskip("nbformat")
    nbclient = pytest.importorskip("nbclient")
    pytest.importorskip("matplotlib")
    pytest.importorskip("ipykernel")
    nb = nbformat.read(EXAMPLES / "study.ipynb", as_version=4)
    assert all(not c.get("outputs") for c in nb.cells if c.cell_type == "code"), "stored without outputs"
    # headless: the inline backend renders each figure with Agg into the cell's PNG output
    monkeypatch.setenv("MPLBACKEND", "module://matplotlib_inline.backend_inline")
    client = nbclient.NotebookClient(
        nb, timeout=300, kernel_name="python3", resources={"metadata": {"path": str(tmp_path)}}
    )
    client.execute()
    printed = "".join(
        o.get("text", "") for c in nb.cells if c.cell_type == "code" for o in c.outputs
    )
    for label in ("minimal", "robust", "zv", "zvd"):
        assert f"{label}: T = " in printed
    figures = [o for c in nb.cells if c.cell_type == "code" for o in c.outputs if "image/png" in o.get("data", {})]
    assert len(figures) >= 5
