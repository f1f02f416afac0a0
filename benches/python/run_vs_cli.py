"""Python `psc.run_json` against the `psc run` binary on the committed problems: the same work
(design, checks, baselines, sweeps), wall-clock, best of `REPEAT` runs each, same machine.

    python benches/python/run_vs_cli.py            (after `maturin develop --release -m python/Cargo.toml`
                                                    and `cargo build --release`)

Prints one line per problem and the total ratio Python / CLI (target: <= 1.2).
"""

import pathlib
import subprocess
import sys
import time

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]
BIN = ROOT / "target" / "release" / "psc"
REPEAT = 3


def best(f):
    times = []
    for _ in range(REPEAT):
        t0 = time.perf_counter()
        out = f()
        times.append(time.perf_counter() - t0)
    return min(times), out


def main():
    total_py = total_cli = 0.0
    for p in sorted((ROOT / "problems").glob("*.json")):
        t_cli, cli = best(lambda: subprocess.run([str(BIN), "run", str(p)], capture_output=True, text=True, check=True).stdout)
        t_py, py = best(lambda: psc.run_json(str(p)))
        assert py == cli, f"{p.name}: Python and CLI output differ"
        total_py += t_py
        total_cli += t_cli
        print(f"{p.name:40s} cli {t_cli:7.3f} s  python {t_py:7.3f} s  ratio {t_py / t_cli:5.2f}")
    print(f"{'total':40s} cli {total_cli:7.3f} s  python {total_py:7.3f} s  ratio {total_py / total_cli:5.2f}")
    return 0 if total_py <= 1.2 * total_cli else 1


if __name__ == "__main__":
    sys.exit(main())
