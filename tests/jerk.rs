//! Issue 19 §3: `limits.max_jerk` bounds |u⃛| = |dü/ds|/τ exactly as a_max bounds |ü|, in
//! fixed-τ designs, the τ searches and the frontier. Every jerk is re-checked here by dense
//! sampling of dü/ds through Legendre's derivative recurrence (not psc's coefficient route).

use psc::internals::problem::load_problem;
use psc::internals::result::{DesignResult, DesignStatus, ProblemResult};
use psc::internals::run::run_problem;

mod common;
use common::dense_max_abs_slope;

/// The bound of the tests (m/s³): the paper tank's derivative design (+8 degrees, τ = 1.6 s)
/// reaches about 60 m/s³ without it.
const J_MAX: f64 = 10.0;

/// The paper tank (n = 5, h/W = 0.1, l/H = 0.6) with the given `limits` extra text (e.g.
/// `, "max_jerk": 10`), designs and further top-level fields.
fn problem(limits_extra: &str, designs: &str, extra: &str) -> ProblemResult {
    let text = format!(
        r#"{{ "name": "jerk-test",
  "plant": {{ "kind": "suspended_tank",
             "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
             "liquid": {{"depth": 0.025, "density": 1000.0}},
             "cable_length": 0.3, "modes": 5 }},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9{limits_extra}}},
  "designs": [{designs}]{extra} }}"#
    );
    run_problem(&load_problem(&text).expect("valid problem")).expect("runs")
}

const MINIMAL: &str = r#"{"label": "minimal", "smoothness": "smooth", "tau": 1.6}"#;

fn derivative(label: &str, tau: &str) -> String {
    format!(
        r#"{{"label": "{label}", "smoothness": "smooth", "tau": {tau}, "extra_degrees": 8, "objective": {{"kind": "derivative"}}}}"#
    )
}

fn bounded() -> String {
    format!(r#", "max_jerk": {J_MAX}"#)
}

/// The design's peak |u⃛| by dense sampling (m/s³).
fn dense_jerk(d: &DesignResult) -> f64 {
    dense_max_abs_slope(d.basis_coefficients.as_ref().expect("coefficients")) / d.tau.unwrap()
}

/// A feasible design whose jerk is within the bound by both routes (the reported exact peak
/// and dense sampling, which can only read lower).
fn assert_bounded(d: &DesignResult) {
    assert_eq!(d.status, DesignStatus::Ok, "{}: {:?}", d.label, d.reason);
    let exact = d.max_abs_jerk.unwrap();
    let dense = dense_jerk(d);
    assert!(exact <= J_MAX * (1.0 + 1e-9), "{}: {exact}", d.label);
    assert!(
        dense <= exact * (1.0 + 1e-12) && dense >= exact * (1.0 - 1e-6),
        "{}: dense {dense}, exact {exact}",
        d.label
    );
    assert!(d.max_abs_acceleration.unwrap() <= 0.9 * (1.0 + 1e-9));
}

#[test]
fn a_robust_design_meets_max_jerk_and_the_minimal_one_is_unchanged() {
    let designs = format!("{MINIMAL}, {}", derivative("derivative", "1.6"));
    let free = problem("", &designs, "");
    let capped = problem(&bounded(), &designs, "");
    // Without the bound the derivative design is far above it (dense route).
    let unbounded = dense_jerk(&free.designs[1]);
    assert!(unbounded > 3.0 * J_MAX, "{unbounded}");
    let d = &capped.designs[1];
    assert_bounded(d);
    // The bound is active: the optimum sits on it, not somewhere below.
    assert!(d.max_abs_jerk.unwrap() >= J_MAX * (1.0 - 1e-6));
    assert!(d.acceleration_bound.as_ref().unwrap().contains("max_jerk"));
    // The minimal design (a square system) needs less than the bound and is the same command.
    let (m0, m1) = (&free.designs[0], &capped.designs[0]);
    assert_bounded(m1);
    assert!(dense_jerk(m0) < J_MAX, "{}", dense_jerk(m0));
    assert_eq!(m0.basis_coefficients, m1.basis_coefficients);
    assert_eq!(m0.max_abs_jerk, m1.max_abs_jerk);
}

#[test]
fn a_bound_below_what_the_square_system_needs_is_infeasible_with_the_numbers() {
    let needs = dense_jerk(&problem("", MINIMAL, "").designs[0]);
    let bound = 0.9 * needs;
    let r = problem(&format!(r#", "max_jerk": {bound}"#), MINIMAL, "");
    let d = &r.designs[0];
    assert_eq!(d.status, DesignStatus::Infeasible);
    let reason = d.reason.as_deref().unwrap();
    assert!(reason.starts_with("max |u⃛| = "), "{reason}");
    assert!(
        reason.contains(&format!("exceeds limits.max_jerk = {bound} m/s³")),
        "{reason}"
    );
    // The reported peak is the one this test samples, to the 6 decimals the reason gives.
    let peak: f64 = reason["max |u⃛| = ".len()..]
        .split(' ')
        .next()
        .unwrap()
        .parse()
        .unwrap();
    assert!((peak - needs).abs() <= 1e-6, "{needs} {reason}");
}

#[test]
fn tau_searches_move_on_to_a_longer_tau_where_the_jerk_bound_fails() {
    let designs = format!(
        r#"{}, {}"#,
        derivative("grid", r#""min""#),
        derivative("exact", r#""exact_min""#)
    );
    let free = problem("", &designs, "");
    let capped = problem(&bounded(), &designs, "");
    for (f, c) in free.designs.iter().zip(&capped.designs) {
        assert_bounded(c);
        let (tf, tc) = (f.tau.unwrap(), c.tau.unwrap());
        assert!(tc >= tf, "{}: {tc} < {tf}", c.label);
        // Here the unbounded minimum needs far more jerk, so the bound moves τ.
        assert!(
            dense_jerk(f) > J_MAX && tc > tf + 0.01,
            "{}: {tf} → {tc}",
            c.label
        );
    }
    // On the grid, the point just below the chosen τ fails (the search stopped at the first
    // feasible one); solved directly, it is infeasible on the jerk bound, with the numbers.
    let below = capped.designs[0].tau.unwrap() - 0.01;
    let r = problem(&bounded(), &derivative("below", &format!("{below:.2}")), "");
    let d = &r.designs[0];
    assert_eq!(d.status, DesignStatus::Infeasible, "{below}");
    let reason = d.reason.as_deref().unwrap();
    assert!(reason.contains("max_jerk = 10"), "{reason}");
    let exact = &capped.designs[1];
    let bracket = exact.tau_search.as_ref().unwrap().bracket.unwrap();
    assert!(bracket[1] - bracket[0] <= 1e-9 && bracket[1] == exact.tau.unwrap());
}

#[test]
fn every_frontier_point_meets_max_jerk() {
    let frontier = r#", "robustness": {"depth": {"range": [-0.3, 0.3], "points": 5}},
  "frontier": {"tau": {"range": [1.3, 1.9], "points": 4}}"#;
    let designs = derivative("derivative", "1.6");
    let free = problem("", &designs, frontier);
    let capped = problem(&bounded(), &designs, frontier);
    let points = |r: &ProblemResult| r.frontier.as_ref().unwrap().families[0].points.clone();
    let (pf, pc) = (points(&free), points(&capped));
    assert_eq!(pf.len(), 4);
    let mut active = 0;
    for (f, c) in pf.iter().zip(&pc) {
        let cf = f
            .basis_coefficients
            .as_ref()
            .expect("feasible without the bound");
        let Some(cc) = c.basis_coefficients.as_ref() else {
            panic!("τ {}: {:?}", c.tau, c.reason);
        };
        let dense = dense_max_abs_slope(cc) / c.tau;
        let exact = c.max_abs_jerk.unwrap();
        assert!(exact <= J_MAX * (1.0 + 1e-9), "τ {}: {exact}", c.tau);
        assert!(
            dense <= exact * (1.0 + 1e-12),
            "τ {}: {dense} {exact}",
            c.tau
        );
        if dense_max_abs_slope(cf) / f.tau > J_MAX {
            active += 1;
            assert!(exact >= J_MAX * (1.0 - 1e-6), "τ {}: {exact}", c.tau);
        }
    }
    assert!(active >= 2, "{active}");
}

/// A semismooth ü starts and ends at 0 with a non-zero slope: its jerk is finite at the stage
/// ends, where the bound must hold too (the exchange grid and the exact maximum include them).
#[test]
fn a_semismooth_design_meets_max_jerk_at_its_ends() {
    let designs = derivative("semismooth", "1.6").replace(r#""smooth""#, r#""semismooth""#);
    let free = problem("", &designs, "");
    assert!(dense_jerk(&free.designs[0]) > J_MAX);
    let d = &problem(&bounded(), &designs, "").designs[0];
    assert_bounded(d);
    // u⃛(0) = (dü/ds)(0)/τ by the closed form P'_j(−1) = (−1)^(j+1) j(j+1)/2 (d/ds = 2 d/dx).
    let c = d.basis_coefficients.as_ref().unwrap();
    let start: f64 = c
        .iter()
        .enumerate()
        .map(|(j, cj)| {
            let sign = if j % 2 == 1 { 1.0 } else { -1.0 };
            sign * cj * (j * (j + 1)) as f64
        })
        .sum::<f64>()
        / d.tau.unwrap();
    assert!(
        start.abs() > 0.1 && start.abs() <= J_MAX * (1.0 + 1e-9),
        "{start}"
    );
}
