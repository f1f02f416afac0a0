//! Property tests: random tank plants (τ in periods of the slowest mode; at least 80 % of the
//! cases reach a design) and modal plants with random τ. Every returned design meets its exact
//! rows to 1e-8 and |ü| ≤ a_max (1 + 1e-9), or is a typed infeasible with a reason. Every
//! command, run through the export path, moves exactly d and ends at rest.
//! Default 48 cases per property; `PROPTEST_CASES=10000 cargo test --release --test properties`
//! runs ten thousand.

use nalgebra::DVector;
use proptest::prelude::*;
use psc::internals::command::{Command, basis};
use psc::internals::design::objectives::{Derivative, Energy, Minimax, Objective, PeakElevation};
use psc::internals::design::{DesignContext, DesignOutcome, rows, solve_at};
use psc::internals::plant::{Plant, TankParams, TankPlant};
use psc::internals::problem::{Limits, Smoothness};
use psc::internals::sim::{self, SimOptions};
use serde_json::{Value, json};
use std::sync::atomic::{AtomicUsize, Ordering};

mod common;

fn smoothness(k: u8) -> Smoothness {
    [
        Smoothness::Unsmooth,
        Smoothness::Semismooth,
        Smoothness::Smooth,
    ][k as usize % 3]
}

/// A tank 0.25 m wide with liquid depth `depth_ratio`·W (container 1.5× the liquid + 5 cm).
fn random_tank(modes: usize, depth_ratio: f64, cable: f64, zeta: f64) -> Plant {
    let width = 0.25;
    Plant::Tank(TankPlant::new(TankParams {
        width,
        height: width * depth_ratio * 1.5 + 0.05,
        container_mass: 10.0,
        container_inertia: 0.01,
        depth: width * depth_ratio,
        density: 1000.0,
        damping_ratio: zeta,
        cable_length: cable,
        gravity: 9.81,
        modes,
    }))
}

/// Checks a design outcome: Ok designs meet the rows and the bound; returns the solution.
fn check(
    plant: &Plant,
    tau: f64,
    sm: Smoothness,
    extra: usize,
    lim: &Limits,
) -> Option<psc::internals::design::DesignSolution> {
    let ss = plant.linear().state_space();
    let degree = rows::minimal_coefficients(plant.coordinates(), sm) + extra - 1;
    let ctx = DesignContext {
        plant,
        ss: &ss,
        tau,
        degree,
        smoothness: sm,
        limits: lim,
        stage: psc::internals::design::Stage::Acceleration,
    };
    match solve_at(&ctx, &Energy { jerk: false }) {
        DesignOutcome::Ok(sol) => {
            let r = rows::exact_rows(&ss, tau, sm, degree, lim.max_velocity);
            let c = DVector::from_column_slice(&sol.coefficients);
            let resid = (&r.matrix * &c - &r.rhs).amax();
            assert!(
                resid <= 1e-8,
                "rows residual {resid:e} (tau {tau}, {sm:?}, extra {extra})"
            );
            let (amax, _) = basis::max_abs(&sol.coefficients);
            assert!(
                amax <= lim.max_acceleration * (1.0 + 1e-9),
                "max |ü| {amax} > {}",
                lim.max_acceleration
            );
            // Independent dense sampling agrees with the exact maximum.
            let dense = (0..=4000)
                .map(|i| basis::eval(&sol.coefficients, i as f64 / 4000.0).abs())
                .fold(0.0, f64::max);
            assert!(dense <= amax * (1.0 + 1e-12));
            Some(sol)
        }
        DesignOutcome::Infeasible { reason, .. } => {
            assert!(!reason.is_empty());
            None
        }
    }
}

/// Random tanks, with τ drawn as 0.8–1.8 periods of the slowest mode and a distance that
/// leaves room for two acceleration stages, so that designs exist for almost every draw (an
/// arbitrary τ in 0.4–2.5 s found one for only about a third: too short for the slowest period
/// or a_max, or too long for the distance). The success path is counted, and must be taken in
/// at least 80 % of the cases.
#[test]
fn random_tanks() {
    let mut config = proptest::test_runner::contextualize_config(ProptestConfig::with_cases(48));
    config.source_file = Some(file!());
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let (drawn, designed) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let strategy = (
        1usize..=10,
        0.02f64..0.8,
        0.1f64..2.0,
        0.0f64..0.1,
        0.8f64..1.8,
        0u8..3,
        0usize..4,
    );
    let run = runner.run(
        &strategy,
        |(modes, depth_ratio, cable, zeta, periods, sm, extra)| {
            let plant = random_tank(modes, depth_ratio, cable, zeta);
            let slowest = 2.0 * std::f64::consts::PI / plant.vib_frequencies()[0];
            let tau = periods * slowest;
            let lim = Limits {
                distance: (2.0 * 0.3 * tau).max(0.6),
                max_velocity: 0.3,
                max_acceleration: 0.9,
                max_jerk: None,
            };
            drawn.fetch_add(1, Ordering::Relaxed);
            if let Some(sol) = check(&plant, tau, smoothness(sm), extra, &lim) {
                designed.fetch_add(1, Ordering::Relaxed);
                // Where the linearisation holds (small swing), the nonlinear residual stays small.
                let cmd = Command::psc(
                    &sol.coefficients,
                    sol.tau,
                    sol.cruise_time(lim.max_velocity),
                );
                let ss = plant.linear().state_space();
                let lin = sim::simulate(&plant, &ss, &cmd, false, SimOptions::default()).unwrap();
                let torb = sim::simulate(
                    &plant,
                    &ss,
                    &psc::internals::command::torb(&lim),
                    false,
                    SimOptions::default(),
                )
                .unwrap();
                let rel = sim::vib_amp(&plant, &lin.final_state)
                    / sim::vib_amp(&plant, &torb.final_state);
                prop_assert!(rel < 1e-6, "linear residual {rel:e} of TORB's");
            }
            Ok(())
        },
    );
    if let Err(e) = run {
        panic!("{e}\n{runner}");
    }
    let (n, ok) = (drawn.into_inner(), designed.into_inner());
    // Binomial noise: below 40 cases a 3 % infeasible rate could dip under 80 % by chance.
    if n >= 40 {
        assert!(
            ok as f64 >= 0.8 * n as f64,
            "only {ok} of {n} random tanks reached a design"
        );
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 48, ..ProptestConfig::default() })]

    #[test]
    fn random_modal_plants(freqs in proptest::collection::vec(0.5f64..60.0, 1..8),
                           zeta in 0.0f64..0.3, tau in 0.4f64..3.0, sm in 0u8..3, extra in 0usize..3) {
        let n = freqs.len();
        let spec = psc::internals::problem::PlantSpec::Modal {
            frequencies: freqs.clone(),
            damping_ratios: Some(vec![zeta; n]),
            participation: Some((0..n).map(|i| 1.0 / (1.0 + i as f64)).collect()),
        };
        let plant = Plant::from_spec(&spec);
        let lim = Limits { distance: 1.0, max_velocity: 0.4, max_acceleration: 1.2, max_jerk: None };
        check(&plant, tau, smoothness(sm), extra, &lim);
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 16, ..ProptestConfig::default() })]

    /// The minimal PSC at the same τ (its coefficients padded with zeros) is a feasible point
    /// of every robust program, so each robust optimum — LP, QP or norm-row program, solved by
    /// clarabel and then by warm-started active-set rounds — measures no worse than it, and
    /// still meets the exact rows and |ü| ≤ a_max.
    #[test]
    fn robust_optima_never_lose_to_the_minimal_design(
        modes in 1usize..=5, depth_ratio in 0.05f64..0.4, cable in 0.2f64..1.0,
        zeta in prop_oneof![Just(0.0f64), 0.0f64..0.05], tau in 1.4f64..2.0, extra in 4usize..9) {
        let plant = random_tank(modes, depth_ratio, cable, zeta);
        let lim = Limits { distance: 0.6, max_velocity: 0.3, max_acceleration: 0.9, max_jerk: None };
        let sm = Smoothness::Smooth;
        let ss = plant.linear().state_space();
        let m0 = rows::minimal_coefficients(plant.coordinates(), sm) - 1;
        let ctx0 = DesignContext { plant: &plant, ss: &ss, tau, degree: m0, smoothness: sm, limits: &lim, stage: psc::internals::design::Stage::Acceleration };
        let DesignOutcome::Ok(minimal) = solve_at(&ctx0, &Energy { jerk: false }) else {
            return Ok(()); // no minimal design at this τ: nothing to compare
        };
        if minimal.max_abs_acceleration > lim.max_acceleration * (1.0 - 1e-7) {
            return Ok(()); // not strictly inside the robust program's bound
        }
        let ctx = DesignContext { degree: m0 + extra, ..ctx0 };
        let mut padded = minimal.coefficients.clone();
        padded.resize(m0 + extra + 1, 0.0);
        let objectives: Vec<Box<dyn Objective>> = vec![
            Box::new(PeakElevation { max_surface: None }),
            Box::new(Minimax::new(Some(0.15), None, 5)),
            Box::new(Derivative { parameters: vec!["frequencies".into()], as_rows: false }),
        ];
        for obj in &objectives {
            let sol = match solve_at(&ctx, obj.as_ref()) {
                DesignOutcome::Ok(sol) => sol,
                DesignOutcome::Infeasible { reason, .. } => {
                    return Err(TestCaseError::fail(format!(
                        "{}: infeasible although the minimal design is feasible: {reason}",
                        obj.name()
                    )));
                }
            };
            let r = rows::exact_rows(&ss, tau, sm, ctx.degree, lim.max_velocity);
            let c = DVector::from_column_slice(&sol.coefficients);
            prop_assert!((&r.matrix * &c - &r.rhs).amax() <= 1e-8);
            prop_assert!(basis::max_abs(&sol.coefficients).0 <= lim.max_acceleration * (1.0 + 1e-9));
            // The peak objective is optimised on its 200-sample grid, the others exactly.
            let (robust, reference) = match obj.name().starts_with("peak") {
                true => (PeakElevation::sampled_peak(&ctx, &sol.coefficients), PeakElevation::sampled_peak(&ctx, &padded)),
                false => (obj.measure(&ctx, &sol.coefficients), obj.measure(&ctx, &padded)),
            };
            prop_assert!(robust <= reference * (1.0 + 1e-6) + 1e-14,
                "{}: robust {robust:e} > minimal {reference:e}", obj.name());
        }
    }
}

/// A one-design problem on a tank as `psc run` reads it, with `export` at `rate_hz`.
fn export_problem(
    tank: Value,
    design: Value,
    rate_hz: f64,
) -> psc::internals::problem::ValidProblem {
    let v = json!({
        "name": "distance",
        "plant": tank,
        "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "simulation": {"dt": 0.01},
        "designs": [design],
        "export": {"rate_hz": rate_hz},
    });
    psc::internals::problem::load_problem(&v.to_string()).unwrap()
}

/// The plant block of a tank 0.25 m wide (as [`random_tank`]).
fn tank_json(modes: usize, depth_ratio: f64, cable: f64, zeta: f64) -> Value {
    let width = 0.25;
    json!({
        "kind": "suspended_tank",
        "container": {"width": width, "height": width * depth_ratio * 1.5 + 0.05, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": width * depth_ratio, "density": 1000.0, "damping_ratio": zeta},
        "cable_length": cable, "gravity": 9.81, "modes": modes,
    })
}

/// The objectives a design may spend its extra degrees on (None: the minimal design).
fn objective_json(k: u8) -> Option<Value> {
    match k % 6 {
        0 => None,
        1 => Some(json!({"kind": "energy"})),
        2 => Some(
            json!({"kind": "derivative", "parameters": ["frequencies", "depth", "cable_length"]}),
        ),
        3 => Some(json!({"kind": "fictitious", "delta": 0.1, "v_tol": 0.2})),
        4 => Some(json!({"kind": "peak_elevation"})),
        _ => Some(json!({"kind": "minimax", "depth": 0.15, "cable_length": 0.2, "points": 5})),
    }
}

/// Runs the problem through the export path (the trajectory files `psc run` writes) and checks
/// every design with a command: it lasts T = τ + d/v_f, its exported trajectory ends at
/// u(T) = d to 1e-9·d and u̇(T) = 0 to 1e-12, and so does the quadrature of ü (the design's
/// `check` and [`Command::end_state`]). Returns how many designs had a command.
fn ends_at_the_distance(
    problem: &psc::internals::problem::ValidProblem,
    tag: &str,
) -> Result<usize, TestCaseError> {
    let run =
        psc::internals::run::run_problem_with(problem, 0, psc::internals::shard::Selection::All)
            .unwrap();
    let dir = common::tmp(tag);
    psc::internals::report::write_all(&dir, &run, false).unwrap();
    let (d, v_f) = (problem.limits.distance, problem.limits.max_velocity);
    let mut with_command = 0;
    for design in &run.result.designs {
        let (Some(c), Some(tau), Some(tc)) =
            (&design.basis_coefficients, design.tau, design.cruise_time)
        else {
            continue;
        };
        with_command += 1;
        let label = &design.label;
        let t_end = design.manoeuvre_time.unwrap();
        prop_assert!(
            (t_end - (tau + d / v_f)).abs() <= 1e-12,
            "{label}: T = {t_end} at tau = {tau}"
        );
        prop_assert!(
            tc >= 0.0 && (tc - (d / v_f - tau)).abs() <= 1e-12,
            "{label}: t_c = {tc}"
        );
        // The exported samples (Command::kinematics_at, the Legendre antiderivatives).
        let text =
            std::fs::read_to_string(dir.join(format!("distance-{label}-trajectory.csv"))).unwrap();
        let last: Vec<f64> = text
            .lines()
            .last()
            .unwrap()
            .split(',')
            .map(|x| x.parse().unwrap())
            .collect();
        prop_assert!(
            (last[0] - t_end).abs() <= 1e-9,
            "{label}: last row at {} not T = {t_end}",
            last[0]
        );
        prop_assert!(
            (last[1] - d).abs() <= 1e-9 * d,
            "{label}: exported u(T) = {} (tau {tau})",
            last[1]
        );
        prop_assert!(
            last[2].abs() <= 1e-12,
            "{label}: exported u̇(T) = {}",
            last[2]
        );
        // The quadrature of ü over the three stages, as the result reports it and recomputed.
        let check = design.check.as_ref().unwrap();
        let (u, v) = Command::psc(c, tau, tc).end_state();
        prop_assert_eq!(check.end.distance_error_m, u - d);
        prop_assert_eq!(check.end.end_velocity, v);
        prop_assert!(
            (u - d).abs() <= 1e-9 * d,
            "{label}: quadrature u(T) − d = {:e}",
            u - d
        );
        prop_assert!(v.abs() <= 1e-12, "{label}: quadrature u̇(T) = {v:e}");
    }
    let _ = std::fs::remove_dir_all(&dir);
    Ok(with_command)
}

/// Every command moves exactly d and ends at rest, whatever its objective, plant damping,
/// smoothness and τ ≤ d/v_f (the deceleration stage −ü covers v_f τ − s_a, not s_a, so the
/// cruise is d/v_f − τ for every design, not (d − 2 s_a)/v_f). At least half of the draws must
/// reach a command (the rest are infeasible at their τ, typed, with a reason).
#[test]
fn every_command_moves_exactly_d_and_ends_at_rest() {
    let mut config = proptest::test_runner::contextualize_config(ProptestConfig::with_cases(24));
    config.source_file = Some(file!());
    let mut runner = proptest::test_runner::TestRunner::new(config);
    let (drawn, commanded) = (AtomicUsize::new(0), AtomicUsize::new(0));
    let strategy = (
        (1usize..=4, 0.05f64..0.4, 0.2f64..1.0),
        prop_oneof![Just(0.0f64), 0.0f64..0.05],
        (0u8..3, 0u8..6, 2usize..7),
        prop_oneof![Just(1.0f64), 0.6f64..1.0],
        prop_oneof![Just(100.0f64), 37.0f64..400.0],
    );
    let run = runner.run(
        &strategy,
        |((modes, depth_ratio, cable), zeta, (sm, objective, extra), tau_frac, rate_hz)| {
            let d_v = 0.6 / 0.3;
            let objective = objective_json(objective);
            let mut design = json!({
                "label": "d", "smoothness": smoothness(sm).name(), "tau": tau_frac * d_v,
                "extra_degrees": if objective.is_some() { extra } else { 0 },
            });
            if let Some(o) = objective {
                design["objective"] = o;
            }
            let tank = tank_json(modes, depth_ratio, cable, zeta);
            let problem = export_problem(tank, design, rate_hz);
            drawn.fetch_add(1, Ordering::Relaxed);
            let n = ends_at_the_distance(&problem, "distance-prop")?;
            commanded.fetch_add(n, Ordering::Relaxed);
            Ok(())
        },
    );
    if let Err(e) = run {
        panic!("{e}\n{runner}");
    }
    let (n, ok) = (drawn.into_inner(), commanded.into_inner());
    if n >= 20 {
        assert!(
            2 * ok >= n,
            "only {ok} of {n} random problems reached a command"
        );
    }
    println!("{ok} of {n} random problems reached a command");
}

/// The example (paper tank n = 5, h/W = 0.1, smooth, τ = 1.6 s, d = 0.6 m): the
/// derivative design (+8 degrees) and the minimax design on depth ±15 % and cable ±20 % (+8)
/// ended at u(T) = 0.59976 m (T = 3.5992 s) and 0.60220 m (T = 3.6073 s) while the cruise was
/// (d − 2 s_a)/v_f; they now end at 0.6 m with T = τ + d/v_f = 3.6 s, as the minimal design does.
#[test]
fn robust_designs_of_the_paper_tank_move_exactly_d() {
    let tank = json!({
        "kind": "suspended_tank",
        "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": 0.025, "density": 1000.0, "damping_ratio": 0.0},
        "cable_length": 0.3, "gravity": 9.81, "modes": 5,
    });
    let designs = [
        json!({"label": "minimal", "smoothness": "smooth", "tau": 1.6}),
        json!({"label": "derivative", "smoothness": "smooth", "tau": 1.6, "extra_degrees": 8,
               "objective": {"kind": "derivative", "parameters": ["frequencies", "depth", "cable_length"]}}),
        json!({"label": "minimax", "smoothness": "smooth", "tau": 1.6, "extra_degrees": 8,
               "objective": {"kind": "minimax", "depth": 0.15, "cable_length": 0.2, "points": 7}}),
    ];
    for design in designs {
        let label = design["label"].as_str().unwrap().to_string();
        let problem = export_problem(tank.clone(), design, 1000.0);
        let run = psc::internals::run::run_problem(&problem).unwrap();
        let r = &run.designs[0];
        assert_eq!(
            r.status,
            psc::internals::result::DesignStatus::Ok,
            "{label}: {:?}",
            r.reason
        );
        assert!(
            (r.manoeuvre_time.unwrap() - 3.6).abs() <= 1e-12,
            "{label}: T = {:?}",
            r.manoeuvre_time
        );
        // s_a: the robust designs are not symmetric (s_a ≠ v_f τ/2 = 0.24 m), so the paper's
        // d − 2 s_a would not be the cruise.
        if label != "minimal" {
            assert!(
                (r.accel_distance.unwrap() - 0.24).abs() > 1e-5,
                "{label}: s_a = {:?}",
                r.accel_distance
            );
        }
        let n = ends_at_the_distance(&problem, "distance-paper").unwrap();
        assert_eq!(n, 1, "{label}");
    }
}
