#!/usr/bin/env python3
"""Largest change of every reported width and Vib% between two result folders.

    python3 benches/compare_results.py OLD_RESULTS NEW_RESULTS

Widths (sweep `width`, `band` edges): absolute change. Vib% (sweep points, grid cells,
`vib_pct*`, `nonlinear_vib_pct_design_plant`): relative change where the old value is above
1e-3 %, absolute below. Also checks that both folders hold the same JSON files and the same
structure (statuses, labels, τ). Exit 1 when a bound (1e-6) is exceeded. Not a test: it needs
the previous results.
"""
import json
import pathlib
import sys

BOUND = 1e-6


def walk(old, new, path, out):
    if isinstance(old, dict):
        assert isinstance(new, dict) and old.keys() == new.keys(), path
        for k in old:
            walk(old[k], new[k], f"{path}.{k}", out)
    elif isinstance(old, list):
        assert isinstance(new, list) and len(old) == len(new), path
        for i, (a, b) in enumerate(zip(old, new)):
            walk(a, b, f"{path}[{i}]", out)
    elif isinstance(old, (int, float)) and not isinstance(old, bool):
        out.append((path, float(old), float(new)))
    else:
        assert old == new, f"{path}: {old!r} -> {new!r}"


def kind(path):
    leaf = path.rsplit(".", 1)[-1]
    if leaf.startswith("width") or leaf.startswith("band"):
        return "width"
    if "vib_pct" in leaf or (leaf.startswith("points[") and path.endswith("[1]")):
        return "vib"
    return None


def main(old_dir, new_dir):
    old_files = sorted(p.name for p in pathlib.Path(old_dir).glob("*.json"))
    new_files = sorted(p.name for p in pathlib.Path(new_dir).glob("*.json"))
    assert old_files == new_files, "different JSON files"
    worst = {"width": (0.0, ""), "vib": (0.0, "")}
    count = {"width": 0, "vib": 0}
    for name in old_files:
        out = []
        walk(json.load(open(f"{old_dir}/{name}")), json.load(open(f"{new_dir}/{name}")), name, out)
        for path, a, b in out:
            k = kind(path)
            if k is None:
                continue
            count[k] += 1
            d = abs(a - b) if k == "width" or abs(a) <= 1e-3 else abs(a - b) / abs(a)
            if d > worst[k][0]:
                worst[k] = (d, f"{path}: {a!r} -> {b!r}")
    for k, label in (("width", "widths (absolute)"), ("vib", "Vib% (relative above 1e-3 %)")):
        print(f"{label}: {count[k]} numbers, max change {worst[k][0]:.3e}  {worst[k][1]}")
    return 0 if max(w[0] for w in worst.values()) < BOUND else 1


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
