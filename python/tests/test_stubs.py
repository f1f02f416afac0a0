"""python/psc.pyi declares every key of the result contract: each dict of every committed
result (results/*.json, written by the command line) has only keys its TypedDict names, and
the module has every function and class the stubs declare."""

import ast
import json
import pathlib

import psc

ROOT = pathlib.Path(__file__).resolve().parents[2]


def typed_dicts():
    tree = ast.parse((ROOT / "python" / "psc.pyi").read_text())
    out = {}
    for node in tree.body:
        if isinstance(node, ast.ClassDef) and any(getattr(b, "id", None) == "TypedDict" for b in node.bases):
            out[node.name] = {s.target.id for s in node.body if isinstance(s, ast.AnnAssign)}
    return out, tree


# Where each TypedDict applies: a path of keys ('[]' for each element of a list).
WHERE = {
    "ProblemResult": [()],
    "PlantSummary": [("plant",)],
    "SimulationSummary": [("simulation",)],
    "BaselineResult": [("torb",), ("baselines", "[]")],
    "Metrics": [("torb", "metrics"), ("baselines", "[]", "metrics"), ("designs", "[]", "metrics")],
    "DesignResult": [("designs", "[]")],
    "CheckReport": [("designs", "[]", "check")],
    "SolverReport": [("designs", "[]", "solver")],
    "TauSearch": [("designs", "[]", "tau_search")],
    "Robustness": [("designs", "[]", "robustness"), ("baselines", "[]", "robustness")],
    "SweepReport": [(o, "[]", "robustness", p) for o in ("designs", "baselines") for p in ("depth", "cable_length", "frequency")],
    "GridReport": [(o, "[]", "robustness", "grid") for o in ("designs", "baselines")],
    "MonteCarloReport": [(o, "[]", "robustness", "monte_carlo") for o in ("designs", "baselines")],
    "Frontier": [("frontier",)],
    "FrontierFamily": [("frontier", "families", "[]")],
    "FrontierPoint": [("frontier", "families", "[]", "points", "[]")],
    "FrontierBaseline": [("frontier", "baselines", "[]")],
    "Widths": [("frontier", "families", "[]", "points", "[]", "widths"), ("frontier", "baselines", "[]", "widths")],
    "Pareto": [("frontier", "pareto")],
    "ParetoPoint": [("frontier", "pareto", p, "[]") for p in ("depth", "cable_length", "frequency")],
}


def at(value, path):
    if not path:
        yield value
        return
    head, rest = path[0], path[1:]
    if head == "[]":
        for v in value if isinstance(value, list) else []:
            yield from at(v, rest)
    elif isinstance(value, dict) and head in value:
        yield from at(value[head], rest)


def test_the_stubs_declare_every_key_of_the_committed_results():
    declared, _ = typed_dicts()
    assert set(WHERE) <= set(declared)
    results = sorted((ROOT / "results").glob("*.json"))
    assert len(results) >= 30
    seen = {name: 0 for name in WHERE}
    for f in results:
        r = json.loads(f.read_text())
        for name, paths in WHERE.items():
            for path in paths:
                for d in at(r, path):
                    extra = set(d) - declared[name]
                    assert not extra, f"{f.name} {'.'.join(path)}: {sorted(extra)} not in {name}"
                    seen[name] += 1
    assert all(seen.values()), {k: v for k, v in seen.items() if not v}


def test_the_stubs_name_what_the_module_has():
    _, tree = typed_dicts()
    names = [n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))]
    stub_only = {n for n in names if n not in dir(psc)}
    assert stub_only <= set(typed_dicts()[0]), stub_only
    for n in ("run", "run_json", "solve", "batch", "merge", "design", "sweep", "Design", "Result"):
        assert n in names and hasattr(psc, n)
