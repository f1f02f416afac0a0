"""Ctrl-C stops a running psc call (the library's cancel flag, polled in the integrator and in
clarabel), and progress= reports the run's work items (issue 20, item 3)."""

import json
import pathlib
import signal
import subprocess
import sys
import time

import pytest

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
MONTE_CARLO = ROOT / "problems" / "monte-carlo-hw01.json"
ROBUST_HW01 = ROOT / "problems" / "robust-vs-minimal-hw01.json"


def heavy_problem():
    """About a minute of work: Monte Carlo with 19000 samples (95000 simulations, under the
    100000 cap) on a five-mode tank."""
    p = json.loads(MONTE_CARLO.read_text())
    p["name"] = "heavy"
    p["robustness"]["monte_carlo"]["samples"] = 19000
    return p


def minimax_problem():
    """One design of about a minute, nearly all of it inside clarabel: minimax over a 41 × 41
    depth × cable-length band on a ten-mode tank with 16 extra degrees."""
    p = json.loads(ROBUST_HW01.read_text())
    p["name"] = "heavy-minimax"
    del p["robustness"]
    p["baselines"] = []
    p["plant"]["modes"] = 10
    objective = {"kind": "minimax", "depth": 0.15, "cable_length": 0.3, "points": 41}
    p["designs"] = [
        {"label": "minimax", "smoothness": "smooth", "tau": 1.6, "extra_degrees": 16, "objective": objective}
    ]
    return p


# The child prints READY once psc is running, then blocks in psc.run.
CHILD = """
import json, sys, threading, time, psc
p = json.loads(sys.stdin.read())
threading.Timer(1.0, lambda: print("READY", flush=True)).start()
t0 = time.monotonic()
try:
    psc.run(p)
    print("FINISHED", flush=True)
except KeyboardInterrupt:
    print("INTERRUPTED %.3f" % time.monotonic(), flush=True)
"""


@pytest.mark.skipif(sys.platform == "win32", reason="SIGINT to a child process")
@pytest.mark.parametrize("problem, wait", [(heavy_problem, 1.0), (minimax_problem, 4.0)])
def test_ctrl_c_stops_a_long_run(problem, wait):
    # Monte Carlo: stops inside the integrator's loop (or while the sample plants are built);
    # minimax: inside one design's clarabel solve (its termination callback).
    child = subprocess.Popen(
        [sys.executable, "-c", CHILD],
        stdin=subprocess.PIPE,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        text=True,
    )
    child.stdin.write(json.dumps(problem()))
    child.stdin.close()
    try:
        assert child.stdout.readline().strip() == "READY"
        time.sleep(wait)  # well inside the long unit
        sent = time.monotonic()
        child.send_signal(signal.SIGINT)
        line = child.stdout.readline().split()
        child.wait(timeout=30)
    finally:
        if child.poll() is None:
            child.kill()
    assert line and line[0] == "INTERRUPTED", (line, child.stderr.read())
    stopped = float(line[1]) - sent
    # The goal is ~0.5 s (one integrator step or clarabel iteration after the next 50 ms
    # check); a generous bound for a loaded CI machine.
    assert stopped < 5.0, stopped
    assert child.returncode == 0


def test_a_later_run_after_an_interrupt_is_not_cancelled():
    # The flag is cleared after the interrupted call: the next one runs to its end.
    stop = []

    def progress(done, total):
        stop.append((done, total))
        raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        psc.run(heavy_problem(), progress=progress)
    assert len(stop) == 1
    assert psc.run_json(ROBUST_HW01) == (ROOT / "results" / "robust-vs-minimal-hw01.json").read_text()


def test_progress_callback_counts_to_the_total():
    seen = []
    r = psc.run(MONTE_CARLO, progress=lambda done, total: seen.append((done, total)))
    assert r == psc.run(MONTE_CARLO)
    assert seen, "called at least once"
    assert all(0 <= d <= t for d, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    # The work items: every design, then every command whose robustness is evaluated
    # (designs with a command and baselines).
    designs = len(r["designs"])
    commands = sum(1 for d in r["designs"] if "basis_coefficients" in d) + len(r["baselines"])
    assert seen[-1] == (designs + commands, designs + commands)


def test_progress_bar_on_stderr(capfd):
    psc.run(ROBUST_HW01, progress=True)
    err = capfd.readouterr().err
    assert "psc" in err
    with pytest.raises(TypeError, match="progress"):
        psc.run(ROBUST_HW01, progress=3)
