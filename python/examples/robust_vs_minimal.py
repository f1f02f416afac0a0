"""Minimal against robust PSC (README "Robust vs minimal", h/W = 0.1): the two commands and
their 5% depth bands, from Python.

    python python/examples/robust_vs_minimal.py [PROBLEM.json] [--plot FILE.png]

Prints each design's manoeuvre time, max |ü| and 5% depth width; with matplotlib installed
(pip install matplotlib) and --plot, draws ü(t), u̇(t) and Vib% over the depth sweep.
"""

import argparse
import pathlib

import numpy as np

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("problem", nargs="?", default=ROOT / "problems" / "robust-vs-minimal-hw01.json")
    ap.add_argument("--plot", metavar="FILE", help="write the figure (needs matplotlib)")
    ap.add_argument("--labels", default="minimal,minimax", help="designs to compare (comma-separated)")
    args = ap.parse_args()

    result = psc.run(args.problem)
    labels = args.labels.split(",")
    designs = {l: psc.design(args.problem, l, result=result) for l in labels}
    factors = np.linspace(-0.3, 0.3, 61)
    sweeps = {}
    for label, d in designs.items():
        entry = d.result
        band = next(x for x in result["designs"] if x["label"] == label)["robustness"]["depth"]
        sweeps[label] = d.sweep("depth", factors)
        print(
            f"{label:>15}: T = {d.manoeuvre_time:.2f} s, max |ü| = {entry['max_abs_acceleration']:.3f} m/s², "
            f"5% depth width = {band['width']:.3f}{' (open)' if band['open'] else ''}"
        )

    if not args.plot:
        return
    try:
        import matplotlib

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt
    except ImportError:
        raise SystemExit("--plot needs matplotlib: pip install matplotlib")
    fig, (ax_a, ax_v, ax_s) = plt.subplots(3, 1, figsize=(7, 9))
    for label, d in designs.items():
        t = np.linspace(0.0, d.manoeuvre_time, 1001)
        ax_a.plot(t, d.acceleration(t), label=label)
        ax_v.plot(t, d.velocity(t), label=label)
        ax_s.plot(100 * factors, sweeps[label], label=label)
    ax_a.set(xlabel="t (s)", ylabel="ü (m/s²)", title="command")
    ax_v.set(xlabel="t (s)", ylabel="u̇ (m/s)")
    ax_s.axhline(result["designs"][0]["robustness"]["tolerance_pct"], color="grey", lw=0.8, ls="--")
    ax_s.set(xlabel="depth change (%)", ylabel="Vib% of TORB", yscale="log", title="depth sweep")
    for ax in (ax_a, ax_v, ax_s):
        ax.legend()
        ax.grid(alpha=0.3)
    fig.tight_layout()
    fig.savefig(args.plot, dpi=120)
    print(f"wrote {args.plot}")


if __name__ == "__main__":
    main()
