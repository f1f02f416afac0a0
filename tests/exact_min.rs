//! `"tau": "exact_min"`: the smallest feasible τ to 1e-9 s, bracketed on the grid and refined by
//! bisection on feasibility (paper Table 3, n = 1, and Table 4, n = 3).

use psc::internals::design::DesignOutcome;
use psc::internals::problem::{DesignSpec, ValidProblem, load_problem};
use psc::internals::run::{ProblemResult, prepare, run_problem};
use psc::internals::search::solve_spec;
use serde_json::Value;

/// The problem file with every `"tau": "min"` design switched to `tau`.
fn run_with(file: &str, tau: &str) -> (ValidProblem, ProblemResult) {
    let text =
        std::fs::read_to_string(format!("{}/problems/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    let mut v: Value = serde_json::from_str(&text).unwrap();
    for d in v["designs"].as_array_mut().unwrap() {
        if d["tau"] == "min" {
            d["tau"] = Value::from(tau);
            d.as_object_mut().unwrap().remove("scan");
        }
    }
    let p = load_problem(&v.to_string()).unwrap();
    let r = run_problem(&p).unwrap();
    (p, r)
}

fn check(file: &str) {
    let (_, grid) = run_with(file, "min");
    let (problem, exact) = run_with(file, "exact_min");
    let setup = prepare(&problem).unwrap();
    let mut checked = 0;
    for (g, e) in grid.designs.iter().zip(&exact.designs) {
        let Some(s) = e.tau_search.as_ref().filter(|s| s.bracket.is_some()) else {
            continue;
        };
        checked += 1;
        let label = &e.label;
        assert_eq!(e.status, "ok", "{label}: {:?}", e.reason);
        let [lo, hi] = s.bracket.unwrap();
        let (tg, t) = (g.manoeuvre_time.unwrap(), e.manoeuvre_time.unwrap());
        let tau = e.tau.unwrap();
        assert!(lo < hi && hi - lo <= 1e-9, "{label}: bracket [{lo}, {hi}]");
        assert_eq!(tau, hi, "{label}: the design is the bracket's feasible end");
        assert!(
            t > tg - 0.01 && t <= tg,
            "{label}: T = {t} outside ({}, {tg}]",
            tg - 0.01
        );
        let tau_g = g.tau.unwrap();
        assert!(
            tau > tau_g - 0.01 - 1e-12 && tau <= tau_g,
            "{label}: τ = {tau}"
        );
        let a_max = exact.torb.max_abs_acceleration;
        let peak = e.max_abs_acceleration.unwrap();
        assert!(peak <= a_max * (1.0 + 1e-9), "{label}: max |ü| = {peak}");
        let active = s.active_constraint.as_deref().unwrap();
        if active == "max_acceleration" {
            assert!(
                (peak - a_max).abs() <= 1e-6 * a_max,
                "{label}: max |ü| = {peak}"
            );
        }
        assert!(s.bisections.unwrap() >= 20, "{label}");
        // the infeasible end really is infeasible: solved again as a fixed τ
        let spec: DesignSpec = serde_json::from_value(serde_json::json!({
            "label": "lo", "smoothness": e.smoothness, "tau": lo
        }))
        .unwrap();
        let out = solve_spec(&setup, &spec).unwrap().outcome;
        assert!(
            matches!(out, DesignOutcome::Infeasible { .. }),
            "{label} at {lo}"
        );
        let json = psc::internals::report::to_json(&exact, false).unwrap();
        assert!(json.contains("\"bracket\"") && json.contains("\"active_constraint\""));
        eprintln!(
            "{file} {label}: T_grid = {tg}, T_exact = {t:.12}, bracket [{lo:.12}, {hi:.12}], {active}, max|ü| = {peak}"
        );
    }
    assert_eq!(checked, 3, "{file}: one exact_min design per smoothness");
}

#[test]
fn table3_exact_minimum_inside_the_grid_interval() {
    check("paper-table3.json");
}

#[test]
fn table4_n3_exact_minimum_inside_the_grid_interval() {
    check("paper-table4-n3.json");
}

#[test]
fn a_feasible_first_grid_point_brackets_from_v_over_a() {
    // On a 2 s grid the first candidate τ = 2 s is already feasible: the bracket's lower end is
    // v_f/a_max (below it ∫ü = v_f is impossible), and bisection walks down from there.
    let text = r#"{"name": "coarse",
        "plant": {"kind": "modal", "frequencies": [4.0, 9.0]},
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "grid", "smoothness": "unsmooth", "tau": "min", "tau_grid": 2.0},
                    {"label": "exact", "smoothness": "unsmooth", "tau": "exact_min", "tau_grid": 2.0}]}"#;
    let r = run_problem(&load_problem(text).unwrap()).unwrap();
    let (g, e) = (&r.designs[0], &r.designs[1]);
    assert_eq!(g.tau, Some(2.0), "the first grid point is feasible");
    let s = e.tau_search.as_ref().unwrap();
    let [lo, hi] = s.bracket.unwrap();
    assert!(
        lo >= 0.3 / 0.9 && hi - lo <= 1e-9 && hi < 2.0,
        "[{lo}, {hi}]"
    );
    assert!(s.bisections.unwrap() >= 29);
    assert_eq!(e.status, "ok");
    assert!(e.max_abs_acceleration.unwrap() <= 0.9 * (1.0 + 1e-9));
    assert_eq!(s.active_constraint.as_deref(), Some("max_acceleration"));
}
