//! The paper's reproduction targets (Tables 3 and 4), the symmetry invariant of undamped exact
//! PSCs, and the simulated checks, all through the same code path as `psc run`.

use psc::internals::command::{Command, basis};
use psc::internals::design::rows;
use psc::internals::plant::Plant;
use psc::internals::problem::load_problem;
use psc::internals::run::{DesignResult, ProblemResult, run_problem};
use psc::internals::sim::{self, SimOptions};

fn run(file: &str) -> ProblemResult {
    let text =
        std::fs::read_to_string(format!("{}/problems/{file}", env!("CARGO_MANIFEST_DIR"))).unwrap();
    run_problem(&load_problem(&text).unwrap()).unwrap()
}

fn design<'a>(r: &'a ProblemResult, label: &str) -> &'a DesignResult {
    r.designs
        .iter()
        .find(|d| d.label == label)
        .unwrap_or_else(|| panic!("no design {label}"))
}

/// Table 3 of the paper (monomial a_k, t in s), n = 1, smallest manoeuvre time.
const TABLE3: [(&str, f64, &[f64]); 3] = [
    ("unsmooth", 3.32, &[0.8596, -6.907, 20.51, -23.15, 8.769]),
    (
        "semismooth",
        3.23,
        &[0.0, 26.82, -263.2, 912.9, -1429.0, 1032.0, -279.7],
    ),
    (
        "smooth",
        3.27,
        &[
            0.0, 0.0, 239.7, -2321.0, 8563.0, -15660.0, 15170.0, -7466.0, 1470.0,
        ],
    ),
];

#[test]
fn table3_coefficients_and_times() {
    let r = run("paper-table3.json");
    assert!(
        (r.torb.manoeuvre_time - 2.33).abs() < 0.005,
        "TORB {}",
        r.torb.manoeuvre_time
    );
    // TORB's own Vib% is 100 by definition, and its re-simulated Vib.Amp agrees with the
    // reference every design's Vib% divides by (recovered from a design's two numbers)
    let m = design(&r, "unsmooth").metrics.as_ref().unwrap();
    let reference = 100.0 * m.vib_amp / m.vib_pct_of_torb;
    assert_eq!(r.torb.metrics.vib_pct_of_torb, 100.0);
    assert!((r.torb.metrics.vib_amp / reference - 1.0).abs() < 1e-8);
    for (label, t, coeffs) in TABLE3 {
        let d = design(&r, label);
        assert_eq!(d.status, "ok", "{label}: {:?}", d.reason);
        assert!(
            (d.manoeuvre_time.unwrap() - t).abs() < 1e-9,
            "{label}: T = {:?}",
            d.manoeuvre_time
        );
        let a = d.coefficients.as_ref().unwrap();
        assert_eq!(a.len(), coeffs.len());
        for (k, (&got, &paper)) in a.iter().zip(coeffs).enumerate() {
            if paper == 0.0 {
                // The paper prints "–": zero by the boundary rows (Eq. 22, 23).
                assert!(
                    got.abs() < 1e-9 * a.iter().fold(0.0f64, |m, x| m.max(x.abs())),
                    "{label} a{k} = {got}"
                );
            } else {
                // Table 3 prints 4 significant digits: within 0.2% (and within print rounding).
                assert!(
                    ((got - paper) / paper).abs() < 2e-3,
                    "{label} a{k}: {got} vs {paper}"
                );
            }
        }
    }
}

/// Table 4 T_min for n = 1, 3, 5 (unsmooth / semismooth / smooth), on the 0.01 s grid.
#[test]
fn table4_minimum_manoeuvre_times() {
    let paper = [
        (1, [3.32, 3.23, 3.27]),
        (3, [3.26, 3.28, 3.35]),
        (5, [3.35, 3.28, 3.29]),
    ];
    for (n, tmin) in paper {
        let r = run(&format!("paper-table4-n{n}.json"));
        for (level, t) in ["unsmooth", "semismooth", "smooth"].iter().zip(tmin) {
            let d = design(&r, &format!("{level}-min"));
            assert_eq!(d.status, "ok");
            let range = d.feasible_range.unwrap();
            assert!(
                (range[0] - t).abs() < 1e-9,
                "n={n} {level}: T_min {} vs paper {t}",
                range[0]
            );
            assert!((d.manoeuvre_time.unwrap() - t).abs() < 1e-9);
            // Undamped: T = τ + d/v_f ≤ 2 d / v_f = 4.00 s, so T_max can never exceed 4.00 s.
            assert!(range[1] <= 4.0 + 1e-9, "n={n} {level}: T_max {}", range[1]);
        }
    }
}

/// The n = 7 row: computed correctly, T_max is 4.00 s for every level (the paper's 4.04 s is
/// impossible); every T on the grid obeys T = τ + d/v_f.
#[test]
fn table4_n7_is_symmetric_and_bounded() {
    let r = run("paper-table4-n7.json");
    for level in ["unsmooth", "semismooth", "smooth"] {
        let d = design(&r, &format!("{level}-min"));
        let range = d.feasible_range.unwrap();
        assert!((range[1] - 4.0).abs() < 1e-9, "{level}: {range:?}");
        let tau = d.tau.unwrap();
        assert!((d.manoeuvre_time.unwrap() - (tau + 2.0)).abs() < 1e-9);
    }
}

/// Undamped exact PSC with no free degree: unique solution, and the time-reversed command meets
/// the same rows, so ü(t) = ü(τ − t): odd Legendre coefficients vanish and s_a = v_f τ / 2.
#[test]
fn undamped_exact_psc_is_symmetric() {
    for file in [
        "paper-table4-n1.json",
        "paper-table4-n5.json",
        "paper-figure4.json",
    ] {
        let r = run(file);
        for d in r.designs.iter().filter(|d| d.status == "ok") {
            let c = d.basis_coefficients.as_ref().unwrap();
            let cmax = c.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            for (j, cj) in c.iter().enumerate().filter(|(j, _)| j % 2 == 1) {
                assert!(cj.abs() < 1e-9 * cmax, "{file} {}: c_{j} = {cj}", d.label);
            }
            let tau = d.tau.unwrap();
            assert!((d.accel_distance.unwrap() - 0.3 * tau / 2.0).abs() < 1e-12);
            for i in 0..=20 {
                let s = i as f64 / 20.0;
                assert!((basis::eval(c, s) - basis::eval(c, 1.0 - s)).abs() < 1e-9 * cmax);
            }
        }
    }
}

fn assert_q_within_ten_percent(r: &ProblemResult, label: &str, paper: f64) {
    let q = design(r, label).metrics.as_ref().unwrap().q_rms_mm.unwrap();
    assert!(
        ((q - paper) / paper).abs() < 0.10,
        "{label}: Q = {q} vs {paper}"
    );
}

/// Q (RMS of Σ q_i over the 0.01 s samples on [0, T], nonlinear model) for n = 1 within 10% of
/// Table 4 at T_min and T_max (the paper's T_max = 3.99 s, i.e. τ = 1.99 s).
#[test]
fn table4_q_within_ten_percent() {
    let r = run("paper-table4-n1.json");
    let q_min = [
        ("unsmooth-min", 2.272),
        ("semismooth-min", 3.269),
        ("smooth-min", 3.608),
    ];
    for (label, paper) in q_min {
        assert_q_within_ten_percent(&r, label, paper);
    }
    let text = std::fs::read_to_string(format!(
        "{}/problems/paper-table4-n1.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut p = load_problem(&text).unwrap().into_inner();
    p.designs.retain(|d| d.label.ends_with("-max"));
    for d in &mut p.designs {
        d.tau = psc::internals::problem::TauSpec::Seconds(1.99);
    }
    let r = run_problem(&psc::internals::problem::ValidProblem::new(p).unwrap()).unwrap();
    for (label, paper) in [
        ("unsmooth-max", 1.036),
        ("semismooth-max", 0.938),
        ("smooth-max", 1.048),
    ] {
        assert_q_within_ten_percent(&r, label, paper);
    }
}

/// Every design of the paper's cases: linear residual ≤ 1e-8 of TORB's, nonlinear Vib% ≤ 1%.
#[test]
fn paper_cases_pass_their_simulated_checks() {
    for file in [
        "paper-table3.json",
        "paper-table4-n3.json",
        "paper-table4-n5.json",
        "paper-figure4.json",
        "paper-figure7-hw02.json",
        "paper-figure7-hw04.json",
        "paper-figure8-lh10.json",
        "paper-figure10-damped-design.json",
    ] {
        let r = run(file);
        for d in &r.designs {
            if d.status == "infeasible" {
                continue; // e.g. semismooth n = 3 at τ = 2.00 s exceeds a_max
            }
            assert_eq!(d.status, "ok", "{file} {}: {:?}", d.label, d.reason);
            let check = d.check.as_ref().unwrap();
            assert!(
                check.linear_residual_rel <= 1e-8,
                "{file} {}: {}",
                d.label,
                check.linear_residual_rel
            );
            let vib = d.metrics.as_ref().unwrap().vib_pct_of_torb;
            assert!(vib <= 1.0, "{file} {}: Vib% = {vib}", d.label);
            assert!(d.max_abs_acceleration.unwrap() <= 0.9 * (1.0 + 1e-9));
        }
    }
}

/// n = 9 modes, smooth, 6 extra degrees: solves with residual ≤ 1e-8 (rows and simulation).
#[test]
fn n9_smooth_with_extra_degrees() {
    let r = run("n9-smooth-extra6.json");
    let d = &r.designs[0];
    assert_eq!(d.status, "ok", "{:?}", d.reason);
    assert_eq!(d.coefficient_count, 2 * 10 + 5 + 6);
    assert!(d.row_residual.unwrap() <= 1e-8);
    assert!(d.check.as_ref().unwrap().linear_residual_rel <= 1e-8);
}

/// Rows against simulation: R(τ) c equals the simulated linear state at τ for an arbitrary
/// polynomial (not a PSC), on a damped five-mode tank: two independent routes to x(τ).
#[test]
fn residual_rows_match_linear_simulation() {
    let text = std::fs::read_to_string(format!(
        "{}/problems/paper-figure10-damped-design.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let p = load_problem(&text).unwrap();
    let plant = Plant::from_spec(&p.plant);
    let ss = plant.linear().state_space();
    let c = [0.4, -0.3, 0.25, 0.1, -0.2, 0.05, 0.15, -0.1, 0.02, 0.07];
    let tau = 1.37;
    let r = rows::residual_rows(&ss, tau, c.len() - 1);
    let x_rows = &r * nalgebra::DVector::from_column_slice(&c);
    let cmd = Command {
        pieces: vec![psc::internals::command::Piece {
            t0: 0.0,
            t1: tau,
            shape: psc::internals::command::Shape::Polynomial {
                coefficients: c.to_vec(),
                tau,
                sign: 1.0,
            },
        }],
    };
    let opts = SimOptions {
        dt: 0.01,
        rtol: 1e-12,
        atol: 1e-14,
    };
    let traj = sim::simulate(&plant, &ss, &cmd, false, opts).unwrap();
    let scale = x_rows.amax();
    for (i, xs) in traj.final_state.iter().enumerate() {
        assert!(
            (xs - x_rows[i]).abs() < 1e-9 * scale,
            "state {i}: sim {xs} vs rows {}",
            x_rows[i]
        );
    }
}

/// `scan` on a fixed-τ design keeps that τ and reports the grid's feasible range beside it
/// (the same range as the `"tau": "min"` scan of Table 4), feasible or not.
#[test]
fn scan_with_a_fixed_tau_reports_the_range() {
    let p = load_problem(
        r#"{"name":"scan-fixed","plant":{"kind":"suspended_tank","container":{"width":0.25,"height":0.5,"mass":10.0,"inertia":0.01},
            "liquid":{"depth":0.025,"density":1000.0},"cable_length":0.3,"modes":1},
            "limits":{"distance":0.6,"max_velocity":0.3,"max_acceleration":0.9},
            "designs":[{"label":"s","smoothness":"semismooth","tau":1.5,"scan":true},
                       {"label":"short","smoothness":"smooth","tau":0.5,"scan":true}]}"#,
    )
    .unwrap();
    let r = run_problem(&p).unwrap();
    let s = design(&r, "s");
    assert_eq!(s.tau, Some(1.5));
    assert_eq!(s.feasible_range, Some([3.23, 4.0]));
    let short = design(&r, "short");
    assert_eq!(short.status, "infeasible");
    assert_eq!(short.feasible_range, Some([3.27, 4.0]));
    assert_eq!(short.smallest_feasible_tau, Some(1.27));
}

/// A fixed τ below v_f/a_max is infeasible for the necessary condition, said in its words:
/// ∫₀^τ ü = v_f with |ü| ≤ a_max needs v_f/τ ≤ a_max (here 0.3/0.3 = 1 > 0.9).
#[test]
fn too_short_tau_names_the_mean_acceleration() {
    let text = std::fs::read_to_string(format!(
        "{}/problems/paper-table3.json",
        env!("CARGO_MANIFEST_DIR")
    ))
    .unwrap();
    let mut v: serde_json::Value = serde_json::from_str(&text).unwrap();
    v["designs"] = serde_json::json!([{"label": "short", "smoothness": "smooth", "tau": 0.3}]);
    let r = run_problem(&load_problem(&v.to_string()).unwrap()).unwrap();
    let d = design(&r, "short");
    assert_eq!(d.status, "infeasible");
    let reason = d.reason.as_deref().unwrap();
    let (v_f, a_max, tau) = (0.3, 0.9, 0.3);
    for part in [
        format!("mean |ü| = v_f/τ = {} m/s²", v_f / tau),
        format!("above a_max = {a_max} m/s²"),
        format!("τ must be ≥ v_f/a_max = {:.6} s", v_f / a_max),
    ] {
        assert!(reason.contains(&part), "{reason} lacks {part}");
    }
}
