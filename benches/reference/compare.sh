#!/usr/bin/env bash
# Runs psc and the independent Python reference (reference.py) on the same job, checks that
# they agree and prints the wall-time ratio.
#
#   benches/reference/compare.sh [PROBLEM.json]        (default problems/paper-table3.json)
#
# The job is the problem file cut to what the reference does: its minimal (extra_degrees = 0)
# and energy designs, `scan`, `robustness` and `baselines` removed. When the file has no
# energy design, every minimal design gets an energy twin "<label>-energy" with
# PSC_ENERGY_EXTRA (default 4) extra degrees: a robust-vs-minimal job. Both programs run the
# same job file. PSC_COMPARE_AS_IS=1 runs the file unchanged.
#
# Agreement: Legendre coefficients max|Δc| / max|c| ≤ 1e-6, manoeuvre time |ΔT| ≤ 1e-9 s,
# Vib.Amp relative ≤ 1e-4 (and the same τ). An energy design that misses these only because
# its |ü| ≤ a_max bound is active (coefficients ill-conditioned at the optimum) is reported
# "agree-objective" when both are feasible and ∫ü² agrees to 1e-7 relative (|ΔT| ≤ 1e-6);
# PSC_COMPARE_STRICT=1 counts that as a failure. Exit status 1 on any disagreement.
#
# Sweep mode (PSC_COMPARE_SWEEP=1, default problem problems/figure11-hw01.json): the job keeps
# the minimal and energy designs and the `robustness` sweeps (depth and cable length; the grid
# too with PSC_COMPARE_GRID=1), drops `baselines`, `scan` and `width_target`: both programs
# rebuild every perturbed tank, re-simulate TORB on it and simulate every design (nonlinear
# Eq. 18, the same rtol/atol). Every Vib% point must agree to 1e-4 relative (sweeps are
# compared point by point, by factor) before the times are reported. PSC_COMPARE_PY_REPS
# defaults to 1 there (the reference needs ~1.5 min for the 2 × 61-point job).
#
# Environment: PSC_REFERENCE_VENV (default /tmp/psc-reference-venv, created with
# numpy scipy cvxpy clarabel if missing), PSC_COMPARE_REPS (psc runs, default 5),
# PSC_COMPARE_PY_REPS (reference runs, default 3). Timings are medians.
set -euo pipefail

here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
root=$(cd "$here/../.." && pwd)
sweep=${PSC_COMPARE_SWEEP:-0}
if [[ $sweep == 1 ]]; then
    problem=${1:-$root/problems/figure11-hw01.json}
    py_reps_default=1
else
    problem=${1:-$root/problems/paper-table3.json}
    py_reps_default=3
fi
venv=${PSC_REFERENCE_VENV:-/tmp/psc-reference-venv}
extra=${PSC_ENERGY_EXTRA:-4}
reps=${PSC_COMPARE_REPS:-5}
py_reps=${PSC_COMPARE_PY_REPS:-$py_reps_default}
export OPENBLAS_NUM_THREADS=1 OMP_NUM_THREADS=1 MKL_NUM_THREADS=1

if [[ ! -x "$venv/bin/python" ]] || ! "$venv/bin/python" -c 'import numpy, scipy, cvxpy, clarabel' 2>/dev/null; then
    echo "compare: creating $venv (numpy scipy cvxpy clarabel)" >&2
    python3 -m venv "$venv"
    "$venv/bin/pip" install --quiet --upgrade pip
    "$venv/bin/pip" install --quiet numpy scipy cvxpy clarabel
fi
py="$venv/bin/python"

echo "compare: building psc (release)" >&2
(cd "$root" && cargo build --release --quiet)
psc="$root/target/release/psc"

work=$(mktemp -d /tmp/psc-compare.XXXXXX)
trap 'rm -rf "$work"' EXIT
job="$work/job.json"
"$py" - "$problem" "$job" "$extra" "${PSC_COMPARE_AS_IS:-0}" "$sweep" "${PSC_COMPARE_GRID:-0}" <<'EOF'
import json, sys
src, dst, extra, as_is = sys.argv[1], sys.argv[2], int(sys.argv[3]), sys.argv[4] == "1"
sweep, grid = sys.argv[5] == "1", sys.argv[6] == "1"
p = json.load(open(src))
def is_energy(d):
    o = d.get("objective")
    return d.get("extra_degrees", 0) > 0 and (
        o is None or (o.get("kind") == "energy" and o.get("measure") in (None, "acceleration")))
if not as_is:
    designs, skipped = [], []
    for d in p["designs"]:
        d = dict(d)
        d.pop("scan", None)
        d.pop("width_target", None)
        if d.get("extra_degrees", 0) == 0 or is_energy(d):
            designs.append(d)
        else:
            skipped.append(d["label"])
    if not sweep and not any(is_energy(d) for d in designs):
        for d in list(designs):
            e = {k: v for k, v in d.items() if k in ("smoothness", "tau", "tau_grid")}
            e.update(label=d["label"] + "-energy", extra_degrees=extra,
                     objective={"kind": "energy"})
            designs.insert(designs.index(d) + 1, e)
    if skipped:
        print("compare: left out (the reference designs minimal and energy PSCs only): "
              + ", ".join(skipped), file=sys.stderr)
    p["designs"] = designs
    p["name"] = p["name"] + "-compare"
    if sweep:
        r = p["robustness"]
        r.pop("frequency", None)
        r.pop("minimax", None)
        if not grid:
            r.pop("grid", None)
    else:
        p.pop("robustness", None)
    p.pop("baselines", None)
json.dump(p, open(dst, "w"), indent=1)
EOF

now() { date +%s.%N; }
median() { sort -g | awk '{a[NR]=$1} END {print (NR%2 ? a[(NR+1)/2] : (a[NR/2]+a[NR/2+1])/2)}'; }

echo "compare: psc run ($reps runs)" >&2
: >"$work/psc.times"
for _ in $(seq "$reps"); do
    t0=$(now)
    "$psc" run "$job" >"$work/psc.json"
    t1=$(now)
    echo "$t1 - $t0" | bc -l >>"$work/psc.times"
done
: >"$work/psc1.times"
for _ in $(seq "$reps"); do
    t0=$(now)
    RAYON_NUM_THREADS=1 "$psc" run "$job" >/dev/null
    t1=$(now)
    echo "$t1 - $t0" | bc -l >>"$work/psc1.times"
done
echo "compare: reference.py ($py_reps runs)" >&2
: >"$work/py.times"
: >"$work/py.compute"
for _ in $(seq "$py_reps"); do
    t0=$(now)
    "$py" "$here/reference.py" "$job" >"$work/py.json"
    t1=$(now)
    echo "$t1 - $t0" | bc -l >>"$work/py.times"
    "$py" -c 'import json,sys; print(json.load(open(sys.argv[1]))["timing_s"]["compute"])' "$work/py.json" >>"$work/py.compute"
done
psc_t=$(median <"$work/psc.times")
psc1_t=$(median <"$work/psc1.times")
py_t=$(median <"$work/py.times")
py_c=$(median <"$work/py.compute")

"$py" - "$work/psc.json" "$work/py.json" "$psc_t" "$py_t" "$py_c" "$job" "$psc1_t" <<'EOF'
import json, os, sys
rs = {d["label"]: d for d in json.load(open(sys.argv[1]))["designs"]}
pyj = json.load(open(sys.argv[2]))
py = {d["label"]: d for d in pyj["designs"]}
psc_t, py_t, py_c = map(float, sys.argv[3:6])
ok = True
notes = []
strict = os.environ.get("PSC_COMPARE_STRICT") == "1"
print(f"job: {sys.argv[6]} ({len(rs)} designs)")
print(f"{'label':22s} {'status':>12s} {'tau':>6s} {'T psc':>14s} {'|dT|':>9s} {'max|dc|/max|c|':>15s} "
      f"{'VibAmp psc':>12s} {'VibAmp py':>12s} {'rel':>9s}  verdict")
for label, r in rs.items():
    p = py.get(label)
    rstat = r["status"]
    if p is None or p["status"] == "unsupported":
        print(f"{label:22s} {rstat:>12s}  (not in the reference: {p and p.get('reason')})")
        continue
    rok = rstat in ("ok", "check_failed")
    if not rok or p["status"] != "ok":
        same = (not rok) and p["status"] != "ok"
        ok &= same
        print(f"{label:22s} psc {rstat} / reference {p['status']}  {'agree' if same else 'DISAGREE'}")
        continue
    c_r, c_p = r["basis_coefficients"], p["coefficients"]
    if len(c_r) != len(c_p):
        ok = False
        print(f"{label:22s} coefficient counts differ: {len(c_r)} vs {len(c_p)}  DISAGREE")
        continue
    dc = max(abs(a - b) for a, b in zip(c_r, c_p)) / max(abs(a) for a in c_r)
    dT = abs(r["manoeuvre_time"] - p["manoeuvre_time"])
    v_r, v_p = r["metrics"]["vib_amp"], p["vib_amp"]
    dv = abs(v_r - v_p) / abs(v_p)
    same_tau = r["tau"] == p["tau"]
    good = dc <= 1e-6 and dT <= 1e-9 and dv <= 1e-4 and same_tau
    verdict = "agree" if good else "DISAGREE"
    if not good and same_tau and "energy" in p:
        # An active |u''| <= a_max plateau makes the coefficients ill-conditioned: accept the
        # same optimum (both feasible, equal energy to 1e-7) unless PSC_COMPARE_STRICT=1.
        a_max = json.load(open(sys.argv[6]))["limits"]["max_acceleration"]
        e_r, e_p = r.get("objective_value"), p["energy"]
        feas = max(r["max_abs_acceleration"], p["max_abs_acceleration"]) <= a_max * (1 + 1e-9)
        de = abs(e_r - e_p) / abs(e_p) if e_r is not None else float("inf")
        if feas and de <= 1e-7 and dv <= 1e-4 and dT <= 1e-6:
            verdict = "agree-objective"
            notes.append(f"{label}: same optimum (int u''^2 {e_r:.12g} psc vs {e_p:.12g} reference, "
                         f"rel {de:.1e}; max|u''| {r['max_abs_acceleration']:.12g} vs "
                         f"{p['max_abs_acceleration']:.12g}) but coefficients differ by {dc:.1e}: "
                         f"the bound is active and the optimum is ill-conditioned in c")
            good = not strict
    ok &= good
    print(f"{label:22s} {rstat:>12s} {r['tau']:6.2f} {r['manoeuvre_time']:14.10f} {dT:9.1e} {dc:15.2e} "
          f"{v_r:12.6e} {v_p:12.6e} {dv:9.1e}  {verdict}")
if "sweeps" in pyj:
    worst, count = 0.0, 0
    for label, r in rs.items():
        ps = pyj["sweeps"].get(label)
        rob = r.get("robustness") or {}
        if ps is None:
            continue
        for key in ("depth", "cable_length"):
            if key not in ps:
                continue
            mine = {f: v for f, v in rob[key]["points"]}
            for f, v in ps[key]:
                if f not in mine:
                    ok = False
                    print(f"{label} {key} {f}: no psc point  DISAGREE")
                    continue
                rel = abs(mine[f] - v) / abs(v)
                worst, count = max(worst, rel), count + 1
                if rel > 1e-4:
                    ok = False
                    print(f"{label} {key} {f}: Vib% psc {mine[f]:.9g} reference {v:.9g} rel {rel:.1e}  DISAGREE")
        if "grid" in ps:
            g = rob["grid"]
            for fd, fc, v in ps["grid"]:
                mine = g["vib_pct"][g["cable_factors"].index(fc)][g["depth_factors"].index(fd)]
                rel = abs(mine - v) / abs(v)
                worst, count = max(worst, rel), count + 1
                if rel > 1e-4:
                    ok = False
                    print(f"{label} grid {fd},{fc}: Vib% psc {mine:.9g} reference {v:.9g} rel {rel:.1e}  DISAGREE")
    print(f"sweeps: {count} Vib% points ({pyj['sweep_simulations']} reference simulations, TORB "
          f"re-simulated per plant), largest relative difference {worst:.1e} (bound 1e-4)")
for n in notes:
    print("note:", n)
psc1_t = float(sys.argv[7])
print(f"wall time (median): psc {psc_t*1e3:.1f} ms ({psc1_t*1e3:.1f} ms with RAYON_NUM_THREADS=1), "
      f"reference {py_t*1e3:.1f} ms (of which compute {py_c*1e3:.1f} ms, "
      f"imports {pyj['timing_s']['imports']*1e3:.0f} ms)")
print(f"speed ratio reference/psc: {py_t/psc_t:.1f}x wall, {py_c/psc_t:.1f}x compute-only; "
      f"one psc thread: {py_t/psc1_t:.1f}x wall, {py_c/psc1_t:.1f}x compute-only")
print("AGREE" if ok else "DISAGREE")
sys.exit(0 if ok else 1)
EOF
