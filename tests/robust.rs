//! Robust objectives (derivative, fictitious frequencies, peak elevation, minimax, energy) on
//! the paper plant (n = 5, h/W = 0.1, l/H = 0.6, smooth, τ = 1.6 s, 8 extra degrees):
//! - each beats the minimal PSC (its coefficients padded with zeros) on its own measure;
//! - each optimum is verified independently: the exact rows, the exact |ü| maximum, and local
//!   optimality along random null-space directions of the equality rows;
//! - infeasible requests say which rows made them so;
//! - the minimax design widens the nonlinear 5% depth band at least threefold (issue
//!   acceptance), and a longer τ widens it further.
//!
//! Run with `--nocapture` to see the numbers.

use nalgebra::{DMatrix, DVector};
use psc::internals::command::{Command, basis};
use psc::internals::design::objectives::{self, Energy, Objective, PeakElevation};
use psc::internals::design::{DesignContext, DesignOutcome, DesignSolution, program, rows};
use psc::internals::plant::Plant;
use psc::internals::problem::{DesignSpec, Smoothness, ValidProblem, load_problem};
use psc::internals::reference::Setup;
use psc::internals::run::{prepare, run_design, run_problem};
use psc::internals::search::solve_spec;
use psc::internals::sim;

const TAU: f64 = 1.6;
const EXTRA: usize = 8;

fn paper_problem(modes: usize) -> ValidProblem {
    let text = format!(
        r#"{{ "name": "robust-test",
  "plant": {{ "kind": "suspended_tank",
             "container": {{"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01}},
             "liquid": {{"depth": 0.025, "density": 1000.0, "damping_ratio": 0.0}},
             "cable_length": 0.3, "gravity": 9.81, "modes": {modes} }},
  "limits": {{"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9}},
  "simulation": {{"modes": {modes}, "dt": 0.01}},
  "designs": [{{"label": "minimal", "smoothness": "smooth", "tau": 1.6}}] }}"#
    );
    load_problem(&text).expect("valid paper problem")
}

fn spec(label: &str, tau: f64, extra: usize, objective: Option<&str>) -> DesignSpec {
    let obj = objective.map_or(String::new(), |o| format!(r#", "objective": {o}"#));
    let text = format!(
        r#"{{"label": "{label}", "smoothness": "smooth", "tau": {tau}, "extra_degrees": {extra}{obj}}}"#
    );
    serde_json::from_str(&text).expect("design spec")
}

fn solve(setup: &Setup, s: &DesignSpec) -> DesignSolution {
    match solve_spec(setup, s).unwrap().outcome {
        DesignOutcome::Ok(sol) => sol,
        DesignOutcome::Infeasible { reason, .. } => panic!("{}: infeasible: {reason}", s.label),
    }
}

fn ctx(setup: &Setup, tau: f64, degree: usize) -> DesignContext<'_> {
    DesignContext {
        plant: &setup.plant,
        ss: &setup.ss,
        tau,
        degree,
        smoothness: Smoothness::Smooth,
        limits: &setup.problem.limits,
        stage: psc::internals::design::Stage::Acceleration,
    }
}

fn padded(c: &[f64], len: usize) -> Vec<f64> {
    let mut v = c.to_vec();
    v.resize(len, 0.0);
    v
}

/// The robust designs under test: label, objective JSON.
const CASES: [(&str, &str); 5] = [
    ("energy", r#"{"kind": "energy"}"#),
    (
        "derivative",
        r#"{"kind": "derivative", "parameters": ["frequencies", "depth", "cable_length"]}"#,
    ),
    (
        "fictitious",
        r#"{"kind": "fictitious", "delta": 0.1, "v_tol": 0.2}"#,
    ),
    ("peak_elevation", r#"{"kind": "peak_elevation"}"#),
    (
        "minimax",
        r#"{"kind": "minimax", "depth": 0.15, "points": 7}"#,
    ),
];

#[test]
fn every_objective_beats_the_minimal_design_on_its_own_measure() {
    let setup = prepare(&paper_problem(5)).unwrap();
    let minimal = solve(&setup, &spec("minimal", TAU, 0, None));
    assert_eq!(minimal.free_coefficients, 0);
    let degree = minimal.coefficients.len() - 1 + EXTRA;
    let c = ctx(&setup, TAU, degree);
    let base = padded(&minimal.coefficients, degree + 1);
    for (label, o) in CASES {
        let s = spec(label, TAU, EXTRA, Some(o));
        let sol = solve(&setup, &s);
        let obj = objectives::objective_from_spec(s.objective.as_ref());
        let own = obj.measure(&c, &sol.coefficients);
        let reported = sol
            .objective_value
            .expect("free coefficients give a measure");
        assert!((own - reported).abs() <= 1e-12 * own.abs().max(1e-300));
        let min = obj.measure(&c, &base);
        println!(
            "{label:>15}: measure {own:.6e}, minimal {min:.6e} (ratio {:.3}); max |ü| {:.6}",
            own / min,
            sol.max_abs_acceleration
        );
        assert!(
            own < 0.9 * min,
            "{label}: {own:e} does not beat minimal {min:e}"
        );
    }
}

/// (ψ, ψ̇/ω') rows and V_ref at ω_k(1 ± Δ) for every mode, as documented in `Fictitious`.
fn fictitious_targets(
    setup: &Setup,
    tau: f64,
    degree: usize,
    delta: f64,
) -> Vec<(DMatrix<f64>, f64)> {
    let modes = objectives::undamped_modes(&setup.plant);
    let (a, t1) = (0.9, 0.3 / 0.9);
    let mut out = Vec::new();
    for (w0, p) in modes.omega.iter().zip(&modes.participation) {
        for sign in [-1.0, 1.0] {
            let w = w0 * (1.0 + sign * delta);
            let envelope = 2.0 * p.abs() * a / (w * w);
            let v_ref = envelope * (w * t1 / 2.0).sin().abs().max(0.1);
            out.push((objectives::modal_residual_rows(w, *p, tau, degree), v_ref));
        }
    }
    out
}

/// xorshift64*: reproducible directions without a dev-dependency.
struct Rng(u64);
impl Rng {
    fn uniform(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64
    }
    fn normal(&mut self) -> f64 {
        (0..12).map(|_| self.uniform()).sum::<f64>() - 6.0
    }
}

/// Local optimality: along random directions in the null space of the equality rows, small
/// steps that stay feasible never lower `value` by more than 1e-7 relative. Returns how many
/// feasible steps were tried.
fn check_local_optimum(
    label: &str,
    c: &[f64],
    z: &DMatrix<f64>,
    value: &dyn Fn(&[f64]) -> f64,
    feasible: &dyn Fn(&[f64]) -> bool,
) -> usize {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    let f0 = value(c);
    let norm = DVector::from_column_slice(c).norm();
    let mut tried = 0;
    for _ in 0..30 {
        let g = DVector::from_fn(z.ncols(), |_, _| rng.normal());
        let d = z * g;
        let d = &d / d.norm();
        for scale in [1e-2, 1e-3, 1e-4, 1e-5, 1e-6] {
            for sign in [1.0, -1.0] {
                let x: Vec<f64> = c
                    .iter()
                    .zip(d.iter())
                    .map(|(a, b)| a + sign * scale * norm * b)
                    .collect();
                if !feasible(&x) {
                    continue;
                }
                tried += 1;
                let f = value(&x);
                assert!(
                    f >= f0 - 1e-7 * f0.abs(),
                    "{label}: step {scale:e} lowers the measure from {f0:.12e} to {f:.12e}"
                );
            }
        }
    }
    tried
}

#[test]
fn every_optimum_is_verified_independently() {
    let setup = prepare(&paper_problem(5)).unwrap();
    let a_max = setup.problem.limits.max_acceleration;
    let v_f = setup.problem.limits.max_velocity;
    for (label, o) in CASES {
        let s = spec(label, TAU, EXTRA, Some(o));
        let sol = solve(&setup, &s);
        let degree = sol.coefficients.len() - 1;
        let cx = ctx(&setup, TAU, degree);
        let obj = objectives::objective_from_spec(s.objective.as_ref());
        // Exact rows, recomputed.
        let ex = rows::exact_rows(&setup.ss, TAU, Smoothness::Smooth, degree, v_f);
        let cv = DVector::from_column_slice(&sol.coefficients);
        let row_err = (&ex.matrix * &cv - &ex.rhs).amax();
        assert!(row_err <= 1e-9, "{label}: exact rows off by {row_err:e}");
        let (mut e, mut f) = (ex.matrix.clone(), ex.rhs.clone());
        if let Some((e2, f2)) = obj.extra_equalities(&cx) {
            let extra_err = (&e2 * &cv - &f2).amax();
            assert!(
                extra_err <= 1e-9,
                "{label}: extra rows off by {extra_err:e}"
            );
            e = DMatrix::from_fn(e.nrows() + e2.nrows(), e.ncols(), |i, j| {
                if i < e.nrows() {
                    e[(i, j)]
                } else {
                    e2[(i - e.nrows(), j)]
                }
            });
            f = DVector::from_iterator(f.len() + f2.len(), f.iter().chain(f2.iter()).copied());
        }
        // The exact maximum of |ü|.
        let (peak, _) = basis::max_abs(&sol.coefficients);
        assert!(peak <= a_max * (1.0 + 1e-9), "{label}: max |ü| = {peak}");
        // Local optimality of what the program minimises.
        let (_, z) = program::eliminate(&e, &f, 1e-9).expect("rows hold");
        let within = |x: &[f64]| basis::max_abs(x).0 <= a_max * (1.0 + 1e-9);
        let tried = match label {
            "fictitious" => {
                // ∫ü² under the cones ‖residual‖ ≤ v_tol V_ref at the fictitious frequencies,
                // rebuilt here from the documented formula (a check of the measure too).
                let targets = fictitious_targets(&setup, TAU, degree, 0.1);
                let ratio = |x: &[f64]| {
                    targets
                        .iter()
                        .map(|(r, v)| (r * DVector::from_column_slice(x)).norm() / v)
                        .fold(0.0, f64::max)
                };
                let own = obj.measure(&cx, &sol.coefficients);
                assert!(
                    (ratio(&sol.coefficients) - own).abs() < 1e-12,
                    "fictitious measure"
                );
                assert!(own <= 0.2 * (1.0 + 1e-9));
                // Random steps leave an active cone at first order: project them onto the
                // tangent space of the active cones (within the null space of the rows).
                let active: Vec<DVector<f64>> = targets
                    .iter()
                    .filter(|(r, v)| (r * &cv).norm() / v > 0.2 * (1.0 - 1e-6))
                    .map(|(r, _)| r.transpose() * (r * &cv))
                    .collect();
                let g = DMatrix::from_fn(active.len(), z.nrows(), |i, j| active[i][j]);
                let (_, tangent) =
                    program::eliminate(&(&g * &z), &DVector::zeros(active.len()), 1.0)
                        .expect("active cone gradients are independent");
                println!("     fictitious: {} active cones", active.len());
                let energy = |x: &[f64]| Energy { jerk: false }.measure(&cx, x);
                let feasible = |x: &[f64]| within(x) && ratio(x) <= 0.2 * (1.0 + 1e-9);
                let dirs = &z * tangent;
                check_local_optimum(label, &sol.coefficients, &dirs, &energy, &feasible)
            }
            "peak_elevation" => {
                let sampled = |x: &[f64]| PeakElevation::sampled_peak(&cx, x);
                // The reported measure (4× finer grid) is within a few per cent of the LP's.
                let fine = obj.measure(&cx, &sol.coefficients);
                let coarse = sampled(&sol.coefficients);
                assert!(
                    fine >= coarse && fine <= 1.02 * coarse,
                    "{fine} vs {coarse}"
                );
                check_local_optimum(label, &sol.coefficients, &z, &sampled, &within)
            }
            _ => {
                let value = |x: &[f64]| obj.measure(&cx, x);
                check_local_optimum(label, &sol.coefficients, &z, &value, &within)
            }
        };
        println!("{label:>15}: rows {row_err:.2e}, max |ü| {peak:.9}, {tried} feasible steps");
        assert!(
            tried >= 20,
            "{label}: only {tried} feasible perturbations tried"
        );
    }
}

#[test]
fn infeasible_requests_say_which_rows() {
    let setup = prepare(&paper_problem(5)).unwrap();
    let cases = [
        (
            spec(
                "zero-derivative",
                1.0,
                4,
                Some(r#"{"kind": "derivative", "as_rows": true}"#),
            ),
            "zero-derivative rows (frequencies)",
        ),
        (
            spec(
                "zero-derivative-long",
                1.9,
                16,
                Some(r#"{"kind": "derivative", "as_rows": true}"#),
            ),
            "are infeasible under |ü| ≤ a_max = 0.9 m/s² at tau = 1.9 s",
        ),
        (
            spec(
                "tiny-surface",
                TAU,
                EXTRA,
                Some(r#"{"kind": "peak_elevation", "max_surface": 1e-6}"#),
            ),
            "max_surface = 0.000001 m",
        ),
        (
            spec(
                "all-fictitious-rows",
                TAU,
                EXTRA,
                Some(r#"{"kind": "fictitious", "delta": 0.1, "v_tol": 0.0}"#),
            ),
            "fictitious-frequency rows (4 per mode",
        ),
    ];
    for (s, expect) in cases {
        let r = run_design(&setup, &s).unwrap();
        let reason = r.reason.clone().unwrap_or_default();
        println!("{}: {} — {reason}", s.label, r.status);
        assert_eq!(r.status, "infeasible", "{}", s.label);
        assert!(reason.contains(expect), "{}: {reason}", s.label);
    }
}

/// W D c = 0 as rows where the plant allows it. On the paper tank the zero-derivative rows are
/// infeasible under a_max for every τ ≤ 2 s tried (even n = 1 with 24 extra degrees: the
/// pendulum period is 1.65 s), so a two-mode modal plant shows the rows at work: the residual
/// of a detuned plant then grows quadratically in the detuning instead of linearly.
#[test]
fn zero_derivative_rows_make_the_residual_quadratic_in_the_detuning() {
    let text = r#"{ "name": "modal-zvd",
      "plant": {"kind": "modal", "frequencies": [5.5, 15.0]},
      "limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
      "designs": [{"label": "minimal", "smoothness": "smooth", "tau": 1.9}] }"#;
    let setup = prepare(&load_problem(text).expect("valid modal problem")).unwrap();
    let tau = 1.9;
    let s = spec(
        "zero-derivative",
        tau,
        6,
        Some(r#"{"kind": "derivative", "as_rows": true}"#),
    );
    let sol = solve(&setup, &s);
    let minimal = solve(&setup, &spec("minimal", tau, 0, None));
    let degree = sol.coefficients.len() - 1;
    let cx = ctx(&setup, tau, degree);
    let d = objectives::Derivative {
        parameters: vec!["frequencies".into()],
        as_rows: false,
    };
    let base = padded(&minimal.coefficients, degree + 1);
    let (got, before) = (d.measure(&cx, &sol.coefficients), d.measure(&cx, &base));
    println!("modal [5.5, 15]: ‖W D c‖ = {got:.3e} (minimal {before:.3e})");
    assert!(got <= 1e-8 * before, "{got:e} vs {before:e}");
    // Residual amplitude on the plant with every frequency scaled by (1 + e).
    let residual = |c: &[f64], e: f64| -> f64 {
        let freqs = [5.5 * (1.0 + e), 15.0 * (1.0 + e)];
        let plant = Plant::Modal(psc::internals::plant::ModalPlant {
            frequencies: freqs.to_vec(),
            damping_ratios: vec![0.0; 2],
            linear: psc::internals::plant::LinearModel {
                m: DMatrix::identity(2, 2),
                c: DMatrix::zeros(2, 2),
                k: DMatrix::from_diagonal(&DVector::from_vec(
                    freqs.iter().map(|w| w * w).collect(),
                )),
                b: DVector::from_element(2, 1.0),
            },
        });
        let x = rows::residual_rows(&plant.linear().state_space(), tau, c.len() - 1)
            * DVector::from_column_slice(c);
        (0..2).map(|i| x[i].hypot(x[2 + i] / freqs[i])).sum()
    };
    for (label, c, expect) in [
        ("zero-derivative", &sol.coefficients, 4.0),
        ("minimal", &base, 2.0),
    ] {
        let (r1, r2) = (residual(c, 0.005), residual(c, 0.01));
        println!(
            "{label}: residual at +0.5% {r1:.3e}, at +1% {r2:.3e} (ratio {:.3})",
            r2 / r1
        );
        assert!(
            (r2 / r1 - expect).abs() < 0.1 * expect,
            "{label}: ratio {}",
            r2 / r1
        );
    }
    assert_eq!(run_design(&setup, &s).unwrap().status, "ok");
}

/// Nonlinear Vib% of TORB (Eq. 25 at the end of the full manoeuvre) of designs on the tank
/// with depth h(1 + f), TORB simulated on that same tank.
struct DepthSweep {
    factors: Vec<f64>,
    torb: Vec<f64>,
}

impl DepthSweep {
    fn new(setup: &Setup, half: f64, points: usize) -> DepthSweep {
        use rayon::prelude::*;
        let factors: Vec<f64> = (0..points)
            .map(|k| -half + 2.0 * half * k as f64 / (points - 1) as f64)
            .collect();
        let torb = factors
            .par_iter()
            .map(|&f| vib_on_depth(setup, &setup.torb_cmd, f))
            .collect();
        DepthSweep { factors, torb }
    }

    fn pct(&self, setup: &Setup, sol: &DesignSolution) -> Vec<f64> {
        use rayon::prelude::*;
        let v_f = setup.problem.limits.max_velocity;
        let cmd = Command::psc(&sol.coefficients, sol.tau, sol.cruise_time(v_f));
        self.factors
            .par_iter()
            .zip(&self.torb)
            .map(|(&f, &t)| 100.0 * vib_on_depth(setup, &cmd, f) / t)
            .collect()
    }

    /// Contiguous band around the nominal depth with Vib% ≤ tol, edges by linear interpolation
    /// (relative depth factors; an edge that reaches the sweep's end is reported there).
    fn band(&self, pct: &[f64], tol: f64) -> (f64, f64) {
        let f = &self.factors;
        let i0 = (0..f.len())
            .min_by(|&a, &b| f[a].abs().total_cmp(&f[b].abs()))
            .expect("points");
        if pct[i0] > tol {
            return (0.0, 0.0);
        }
        let edge = |step: isize| -> f64 {
            let mut i = i0 as isize;
            loop {
                let j = i + step;
                if j < 0 || j as usize >= f.len() {
                    return f[i as usize];
                }
                let (a, b) = (i as usize, j as usize);
                if pct[b] > tol {
                    return f[a] + (tol - pct[a]) / (pct[b] - pct[a]) * (f[b] - f[a]);
                }
                i = j;
            }
        };
        (edge(-1), edge(1))
    }
}

fn vib_on_depth(setup: &Setup, cmd: &Command, f: f64) -> f64 {
    let Plant::Tank(t) = &setup.plant else {
        unreachable!("tank problem")
    };
    let plant = objectives::perturbed_tank(t, f, 0.0);
    let ss = plant.linear().state_space();
    sim::vib_amp(
        &plant,
        &sim::simulate(&plant, &ss, cmd, true, setup.opts)
            .unwrap()
            .final_state,
    )
}

/// Issue acceptance: n = 5, smooth, τ = 1.6 s, minimax over depth ±15% (7 points, 8 extra
/// degrees) at least triples the nonlinear 5% depth band of the minimal design (depth varied
/// ±30% on 61 points), and τ = 1.9 s widens it further.
#[test]
fn minimax_triples_the_five_percent_depth_band() {
    let setup = prepare(&paper_problem(5)).unwrap();
    let sweep = DepthSweep::new(&setup, 0.3, 61);
    let minimax = r#"{"kind": "minimax", "depth": 0.15, "points": 7}"#;
    let mut widths = Vec::new();
    for (label, tau, extra, o) in [
        ("minimal", 1.6, 0, None),
        ("minimax", 1.6, EXTRA, Some(minimax)),
        ("minimax", 1.9, EXTRA, Some(minimax)),
    ] {
        let sol = solve(&setup, &spec(label, tau, extra, o));
        let pct = sweep.pct(&setup, &sol);
        let (lo, hi) = sweep.band(&pct, 5.0);
        println!(
            "tau {tau} {label}: 5% depth band [{lo:+.4}, {hi:+.4}], width {:.4}; Vib% at -15%/0/+15%: {:.3} {:.4} {:.3}",
            hi - lo,
            pct[15],
            pct[30],
            pct[45]
        );
        widths.push(hi - lo);
    }
    println!(
        "minimax / minimal at tau 1.6: {:.3}; minimax 1.9 / 1.6: {:.3}",
        widths[1] / widths[0],
        widths[2] / widths[1]
    );
    assert!(widths[0] > 0.0);
    assert!(
        widths[1] >= 3.0 * widths[0],
        "minimax width {} < 3 × minimal {}",
        widths[1],
        widths[0]
    );
    assert!(widths[2] > widths[1], "tau 1.9 does not widen the band");
}

/// The shipped comparison problems run: every design ok (none needs check_failed).
#[test]
fn robust_vs_minimal_problems_run() {
    for hw in ["01", "02", "04"] {
        let path = format!(
            "{}/problems/robust-vs-minimal-hw{hw}.json",
            env!("CARGO_MANIFEST_DIR")
        );
        let text = std::fs::read_to_string(&path).expect("problem file");
        let result = run_problem(&load_problem(&text).expect("valid problem")).unwrap();
        assert_eq!(result.designs.len(), 6);
        for d in &result.designs {
            println!(
                "hw{hw} {:>15}: {} objective value {:?}",
                d.label, d.status, d.objective_value
            );
            assert_eq!(d.status, "ok", "hw{hw} {}: {:?}", d.label, d.reason);
        }
    }
}
