//! Warm starts (and KKT polishing) only speed the exchange rounds up: every design with free
//! coefficients in the committed problem files has the same optimum with warm starts off, and
//! with clarabel alone, as with the default options; each solution meets the exact rows and
//! |ü| ≤ a_max.
//!
//! Run with `--nocapture` to see the differences.

use psc::internals::design::{
    self, ACCEL_TOLERANCE, DesignContext, DesignOutcome, DesignSolution, SolveOptions,
    objective_from_spec,
};
use psc::internals::problem::{DEFAULT_TAU_GRID, DesignSpec, TauSpec, ValidProblem, load_problem};
use psc::internals::search::design_degree;

/// Relative agreement of the objective values. The paths differ in more than rounding: each
/// round's solution picks the next exchange points, so different paths end on slightly
/// different grids, and clarabel alone (or a polish that cannot be verified) leaves points at
/// clarabel's 1e-8 accuracy. Seen: at most 1.3e-8 with warm starts off, 5.6e-8 for clarabel
/// alone.
const OBJECTIVE: f64 = 1e-7;
/// The same for a hoist-aware design (two stages designed in turn): its objective is the
/// larger of the two stages', and the deceleration stage's depends on the acceleration stage's
/// distance s_a (its distance row), which moves along the acceleration stage's (nearly) flat
/// optimal face with the path. Seen: at most 7e-7 (the hoisting tank's derivative design with
/// clarabel alone), 4e-7 on the hoisting pendulum's minimax design.
const OBJECTIVE_TWO_STAGE: f64 = 1e-5;
/// Largest coefficient difference, relative to 1 + max |c|. Seen: at most 1.5e-4 (the
/// minimax design on hw04, an LP with a nearly flat optimal face), below 1e-5 elsewhere.
const COEFFICIENTS: f64 = 1e-3;

fn problems() -> Vec<(String, ValidProblem)> {
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/problems");
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .expect("problems/")
        .map(|e| e.expect("entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .collect();
    files.sort();
    files
        .into_iter()
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("readable problem");
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            let problem = load_problem(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
            (name, problem)
        })
        .collect()
}

/// The design as `solve_spec` solves it (its fixed τ, or the smallest feasible one on its
/// grid), with the program solved as `options` say.
fn solve(problem: &ValidProblem, spec: &DesignSpec, options: &SolveOptions) -> DesignSolution {
    // The plant psc designs `spec` on (on a hoisting plant: its `hoist`, default aware).
    let setup = psc::internals::run::prepare(problem).unwrap();
    let dp = setup.design_plant(spec);
    let (plant, ss) = (dp.plant, dp.ss);
    let objective = objective_from_spec(spec.objective.as_ref());
    let degree = design_degree(plant, spec);
    let limits = &problem.limits;
    let solve_at = |tau: f64| {
        let ctx = DesignContext {
            plant,
            ss,
            tau,
            degree,
            smoothness: spec.smoothness,
            limits,
            stage: psc::internals::design::Stage::Acceleration,
        };
        design::solve_at_with(&ctx, objective.as_ref(), options)
    };
    let outcome = match spec.tau {
        TauSpec::Seconds(tau) => solve_at(tau),
        TauSpec::Keyword(_) => {
            let grid = spec.tau_grid.unwrap_or(DEFAULT_TAU_GRID);
            match design::search_tau(grid, limits, false, solve_at).best {
                Some(best) => DesignOutcome::Ok(best),
                None => panic!("{}: no feasible τ ({options:?})", spec.label),
            }
        }
    };
    match outcome {
        DesignOutcome::Ok(sol) => sol,
        DesignOutcome::Infeasible { reason, .. } => {
            panic!("{}: infeasible ({options:?}): {reason}", spec.label)
        }
    }
}

/// The solution meets the exact rows and the acceleration bound.
fn check_feasible(at: &str, sol: &DesignSolution, a_max: f64) {
    assert!(
        sol.row_residual <= 1e-9,
        "{at}: row residual {:.3e}",
        sol.row_residual
    );
    assert!(
        sol.max_abs_acceleration <= a_max * (1.0 + ACCEL_TOLERANCE),
        "{at}: max |ü| = {} > a_max = {a_max}",
        sol.max_abs_acceleration
    );
}

/// `other` has the optimum of `reference`: the same τ, objective values within `OBJECTIVE`
/// (relative) and coefficients within `COEFFICIENTS` of 1 + max |c|.
fn check_same_optimum(at: &str, reference: &DesignSolution, other: &DesignSolution) {
    assert_eq!(reference.tau, other.tau, "{at}: τ");
    let (a, b) = (
        reference.objective_value.expect("free coefficients"),
        other.objective_value.expect("free coefficients"),
    );
    let rel = (a - b).abs() / a.abs().max(b.abs()).max(f64::MIN_POSITIVE);
    let scale = 1.0
        + reference
            .coefficients
            .iter()
            .fold(0.0f64, |m, c| m.max(c.abs()));
    let dc = reference
        .coefficients
        .iter()
        .zip(&other.coefficients)
        .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()))
        / scale;
    println!("{at}: objective {a:.12e} vs {b:.12e} (rel {rel:.1e}), coefficients {dc:.1e}");
    let tol = if reference.deceleration.is_some() {
        OBJECTIVE_TWO_STAGE
    } else {
        OBJECTIVE
    };
    assert!(rel <= tol, "{at}: objective {a} vs {b} (rel {rel:.3e})");
    assert!(dc <= COEFFICIENTS, "{at}: coefficients differ by {dc:.3e}");
}

#[test]
fn warm_starts_do_not_change_the_optima() {
    let mut designs = 0;
    let mut warm_designs = 0;
    for (name, problem) in problems() {
        let a_max = problem.limits.max_acceleration;
        for spec in problem.designs.iter().filter(|d| d.extra_degrees > 0) {
            let at = format!("{name} / {}", spec.label);
            let default = solve(&problem, spec, &SolveOptions::DEFAULT);
            let no_warm = solve(&problem, spec, &SolveOptions::NO_WARM_START);
            let clarabel = solve(&problem, spec, &SolveOptions::CLARABEL_ONLY);
            assert!(default.free_coefficients > 0, "{at}: no free coefficient");
            for (what, sol) in [
                ("default", &default),
                ("no warm start", &no_warm),
                ("clarabel only", &clarabel),
            ] {
                check_feasible(&format!("{at} ({what})"), sol, a_max);
            }
            // The switch is in effect: only the default path takes active-set steps.
            let warmed = |sol: &DesignSolution| sol.bound_assurance.contains("active-set steps");
            assert!(
                !warmed(&no_warm) && !warmed(&clarabel),
                "{at}: warm-started"
            );
            warm_designs += usize::from(warmed(&default));
            check_same_optimum(&format!("{at} (no warm start)"), &default, &no_warm);
            check_same_optimum(&format!("{at} (clarabel only)"), &default, &clarabel);
            designs += 1;
        }
    }
    assert!(
        designs >= 16,
        "only {designs} designs with free coefficients"
    );
    println!("{warm_designs} of {designs} designs warm-started by default");
    assert!(warm_designs > 0, "no design was warm-started by default");
}
