"""psc.identify: the command line's identification, with arrays in and out."""

import json
import pathlib
import subprocess

import numpy as np
import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
DECAY = ROOT / "problems" / "records" / "two-mode-decay.csv"
TORB = ROOT / "problems" / "records" / "table3-torb.csv"
TABLE3 = ROOT / "problems" / "paper-table3.json"


def test_one_damped_sinusoid_from_arrays():
    # closed form, noise free: the fit returns the truth
    wn, z = 2 * np.pi * 1.5, 0.03
    wd = wn * np.sqrt(1 - z * z)
    t = 0.2 + 0.004 * np.arange(2000)
    y = 0.5 * np.exp(-z * wn * (t - 0.2)) * np.cos(wd * (t - 0.2) + 0.1)
    r = psc.identify(t, y, modes=1)
    m = r["signals"][0]["modes"][0]
    assert m["damping_ratio"]["value"] == pytest.approx(z, rel=1e-7)
    assert m["f_n_hz"]["value"] == pytest.approx(1.5, rel=1e-9)
    lo, hi = m["f_n_hz"]["ci95"]
    assert lo <= 1.5 <= hi
    assert r["t"].shape == t.shape
    assert np.max(np.abs(r["signals"][0]["fitted"] - y)) < 1e-9


def test_record_file_matches_the_command_line():
    r = psc.identify(DECAY)
    modes = r["signals"][0]["modes"]
    assert [round(m["f_n_hz"]["value"], 2) for m in modes] == [0.8, 2.9]
    cli = subprocess.run(
        ["cargo", "run", "--release", "-q", "--manifest-path", str(ROOT / "Cargo.toml"), "--", "identify", str(DECAY)],
        capture_output=True, text=True, check=True,
    )
    want = json.loads(cli.stdout)
    del r["t"]
    for s in r["signals"]:
        del s["fitted"]
    assert r == want


def test_grey_box_fits_the_tank():
    r = psc.identify(TORB, plant=TABLE3, fit=["depth", "cable_length"])
    depth, cable = r["parameters"]
    assert depth["estimate"]["value"] == pytest.approx(0.025 * 1.06, rel=0.01)
    assert cable["estimate"]["value"] == pytest.approx(0.3 * 0.96, rel=0.01)
    assert set(r["fitted"]) == {"theta_rad", "sum_q_m"}
    assert r["identified_problem"]["plant"]["cable_length"] == cable["estimate"]["value"]


def test_bad_record_names_row_and_column():
    t = 0.01 * np.arange(100)
    y = np.cos(3 * t) * np.exp(-0.1 * t)
    y[10] = np.nan
    with pytest.raises(psc.InputError) as e:
        psc.identify(t, y)
    assert e.value.path == "row 12, column y"
    with pytest.raises(ValueError):
        psc.identify(t, y[:50])
