//! Property tests: random tank plants (τ in periods of the slowest mode; at least 80 % of the
//! cases reach a design) and modal plants with random τ. Every returned design meets its exact
//! rows to 1e-8 and |ü| ≤ a_max (1 + 1e-9), or is a typed infeasible with a reason.
//! Default 48 cases per property; `PROPTEST_CASES=10000 cargo test --release --test properties`
//! runs ten thousand.

use nalgebra::DVector;
use proptest::prelude::*;
use psc::command::{Command, basis};
use psc::design::objectives::{Derivative, Energy, Minimax, Objective, PeakElevation};
use psc::design::{DesignContext, DesignOutcome, rows, solve_at};
use psc::plant::{Plant, TankParams, TankPlant};
use psc::problem::{Limits, Smoothness};
use psc::sim::{self, SimOptions};
use std::sync::atomic::{AtomicUsize, Ordering};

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
) -> Option<psc::design::DesignSolution> {
    let ss = plant.linear().state_space();
    let degree = rows::minimal_coefficients(plant.coordinates(), sm) + extra - 1;
    let ctx = DesignContext {
        plant,
        ss: &ss,
        tau,
        degree,
        smoothness: sm,
        limits: lim,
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
                    &psc::command::torb(&lim),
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
        let spec = psc::problem::PlantSpec::Modal {
            frequencies: freqs.clone(),
            damping_ratios: Some(vec![zeta; n]),
            participation: Some((0..n).map(|i| 1.0 / (1.0 + i as f64)).collect()),
        };
        let plant = Plant::from_spec(&spec).unwrap();
        let lim = Limits { distance: 1.0, max_velocity: 0.4, max_acceleration: 1.2 };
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
        let lim = Limits { distance: 0.6, max_velocity: 0.3, max_acceleration: 0.9 };
        let sm = Smoothness::Smooth;
        let ss = plant.linear().state_space();
        let m0 = rows::minimal_coefficients(plant.coordinates(), sm) - 1;
        let ctx0 = DesignContext { plant: &plant, ss: &ss, tau, degree: m0, smoothness: sm, limits: &lim };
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
