//! Hoisting (issue 22): the LTV integrator and the LTV rows against the closed form of the
//! free pendulum with a constant hoist speed. With L = L₀ + v t, L θ̈ + 2 L̇ θ̇ + g θ = 0 has
//! θ = L^(−1/2) [C₁ J₁(z) + C₂ Y₁(z)], z = 2√(gL)/|v|; Bessel functions from `libm` (musl's
//! j0/j1/y0/y1), independent of psc.

use nalgebra::{DMatrix, DVector};
use psc::internals::command::basis;
use psc::internals::design::ltv_rows::{LtvOptions, propagate, stage_rows};
use psc::internals::design::rows::residual_rows;
use psc::internals::plant::hoist::{Hoist, HoistShape, HoistedPendulum, HoistedTank, LtvModel};
use psc::internals::plant::{Plant, TankParams, TankPlant};
use std::f64::consts::PI;

const G: f64 = 9.81;

/// The two fundamental solutions y₁ = L^(−1/2) J₁(z), y₂ = L^(−1/2) Y₁(z) and their time
/// derivatives at length L, hoist speed v: dz/dL = z/(2L), B₁' = B₀ − B₁/z, so
/// ẏ = (v/2) L^(−3/2) (z B₀(z) − 2 B₁(z)).
fn fundamental(l: f64, v: f64) -> [(f64, f64); 2] {
    let z = 2.0 * (G * l).sqrt() / v.abs();
    let pair = |b0: f64, b1: f64| (b1 / l.sqrt(), 0.5 * v * l.powf(-1.5) * (z * b0 - 2.0 * b1));
    [
        pair(libm::j0(z), libm::j1(z)),
        pair(libm::y0(z), libm::y1(z)),
    ]
}

/// A linear hoist from `from` to `to` over the whole manoeuvre of `period` s: constant speed
/// v = (to − from)/period on (0, period), its kinks at the manoeuvre's ends.
fn pendulum(from: f64, to: f64, period: f64) -> (HoistedPendulum, f64) {
    let hoist = Hoist {
        to,
        start: 0.0,
        duration: 1.0,
        shape: HoistShape::Linear,
    };
    let p = HoistedPendulum {
        gravity: G,
        damping_ratio: 0.0,
        hoist: hoist.profile(from, period).unwrap(),
    };
    (p, (to - from) / period)
}

/// Cases: lowering and raising, slow (z ≈ 23–32) and fast (z ≈ 2–4) hoists.
const CASES: [(f64, f64, f64); 4] = [
    (0.3, 0.6, 2.0),
    (0.6, 0.3, 2.0),
    (0.3, 0.6, 0.2),
    (0.6, 0.3, 0.2),
];

/// musl's Bessel functions obey the Wronskian J₁Y₀ − J₀Y₁ = 2/(πz) on the range used.
#[test]
fn bessel_wronskian_holds() {
    for k in 0..200 {
        let z = 1.5 + 0.2 * k as f64;
        let w = libm::j1(z) * libm::y0(z) - libm::j0(z) * libm::y1(z);
        assert!((w - 2.0 / (PI * z)).abs() < 1e-15 / z, "z = {z}");
    }
}

/// The free response from (θ₀, θ̇₀): C₁, C₂ fitted at t = 0, the integrator matched at
/// twelve times along the hoist to 1e-11 of the amplitude (the issue asks 1e-9).
#[test]
fn free_pendulum_matches_bessel_closed_form() {
    for (from, to, period) in CASES {
        let (pend, v) = pendulum(from, to, period);
        let x0 = DVector::from_vec(vec![0.01, -0.02]);
        let [(a1, da1), (a2, da2)] = fundamental(from, v);
        let det = a1 * da2 - a2 * da1;
        let c1 = (x0[0] * da2 - a2 * x0[1]) / det;
        let c2 = (a1 * x0[1] - da1 * x0[0]) / det;
        let amp = x0[0].abs().max(x0[1].abs() / (G / to.max(from)).sqrt());
        for k in 1..=12 {
            let t = period * k as f64 / 12.0;
            let l = from + v * t;
            assert!((pend.hoist.length(t) - l).abs() < 1e-15);
            let [(y1, dy1), (y2, dy2)] = fundamental(l, v);
            let (th, dth) = (c1 * y1 + c2 * y2, c1 * dy1 + c2 * dy2);
            let x = propagate(&pend, 0.0, t, &x0, &|_| 0.0, LtvOptions::default());
            let w = (G / l).sqrt();
            assert!(
                (x[0] - th).abs() <= 1e-11 * amp && (x[1] - dth).abs() <= 1e-11 * amp * w,
                "{from}->{to} over {period} s, t = {t}: ({}, {}) vs ({th}, {dth})",
                x[0],
                x[1]
            );
        }
    }
}

/// The LTV rows of a stage [t₀, t₁] inside the hoist against variation of parameters on the
/// closed form: θ(t₁) = ∫ (y₁(s) y₂(t₁) − y₁(t₁) y₂(s)) / W(s) · P̃_k(s)/L(s) ds with
/// W = y₁ẏ₂ − ẏ₁y₂ = v/(π L²), by composite Simpson (40 000 intervals); to 1e-11 of each row.
#[test]
fn ltv_rows_match_bessel_variation_of_parameters() {
    let m = 8;
    for (from, to, period) in CASES {
        let (pend, v) = pendulum(from, to, period);
        let (t0, t1) = (0.1 * period, 0.75 * period);
        let rows = stage_rows(&pend, t0, t1, m);
        let [(y1e, dy1e), (y2e, dy2e)] = fundamental(from + v * t1, v);
        let n = 40_000;
        let h = (t1 - t0) / n as f64;
        let mut theta = vec![0.0; m + 1];
        let mut dtheta = vec![0.0; m + 1];
        for i in 0..=n {
            let s = t0 + i as f64 * h;
            let l = from + v * s;
            let [(y1, _), (y2, _)] = fundamental(l, v);
            let wr = v / (PI * l * l);
            let simpson = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            } * h
                / 3.0;
            let p = basis::values((s - t0) / (t1 - t0), m);
            for k in 0..=m {
                let f = simpson * p[k] / (l * wr);
                theta[k] += (y1 * y2e - y1e * y2) * f;
                dtheta[k] += (y1 * dy2e - dy1e * y2) * f;
            }
        }
        let scale = (rows.row(0).amax(), rows.row(1).amax());
        for k in 0..=m {
            assert!(
                (rows[(0, k)] - theta[k]).abs() <= 1e-11 * scale.0
                    && (rows[(1, k)] - dtheta[k]).abs() <= 1e-11 * scale.1,
                "{from}->{to} over {period} s, column {k}: ({}, {}) vs ({}, {})",
                rows[(0, k)],
                rows[(1, k)],
                theta[k],
                dtheta[k]
            );
        }
    }
}

/// The minimal unsmooth PSC of one stage from its rest rows R (2N × (2N + 1)): R c = 0 (each
/// row scaled by its largest entry) and ∫ü = Δv over the stage (c₀ = Δv/τ: ∫₀¹ P̃_j = δ_j0).
fn square_design(rows: &DMatrix<f64>, tau: f64, dv: f64) -> Vec<f64> {
    let n = rows.nrows();
    let mut e = DMatrix::zeros(n + 1, n + 1);
    let mut f = DVector::zeros(n + 1);
    for i in 0..n {
        e.set_row(i, &(rows.row(i) / rows.row(i).amax()));
    }
    e[(n, 0)] = 1.0;
    f[n] = dv / tau;
    e.lu().solve(&f).unwrap().iter().copied().collect()
}

/// ẋ = A(t) x + b(t) ü(t) from rest over [t₀, t₁] by classical RK4 with `steps` equal steps:
/// a second integrator, independent of the Gauss collocation behind the rows.
fn rk4(
    model: &dyn LtvModel,
    t0: f64,
    t1: f64,
    acc: &dyn Fn(f64) -> f64,
    steps: usize,
) -> DVector<f64> {
    let f = |t: f64, x: &DVector<f64>| {
        let (a, b) = model.state_space(t);
        a * x + b * acc(t)
    };
    let h = (t1 - t0) / steps as f64;
    let mut x = DVector::zeros(model.states());
    for k in 0..steps {
        let t = t0 + k as f64 * h;
        let k1 = f(t, &x);
        let k2 = f(t + h / 2.0, &(&x + &k1 * (h / 2.0)));
        let k3 = f(t + h / 2.0, &(&x + &k2 * (h / 2.0)));
        let k4 = f(t + h, &(&x + &k3 * h));
        x += (k1 + k2 * 2.0 + k3 * 2.0 + k4) * (h / 6.0);
    }
    x
}

/// The LTV rows as equality rows: a hoist-aware minimal PSC of each stage (acceleration on
/// [0, τ], deceleration on [T − τ, T], each with its own coefficients), flown on the hoisted
/// tank by RK4 (5 000 steps), ends at rest to ≤ 1e-8 of the residual that the same PSC designed at the fixed
/// length l₀ (today's rows) leaves there, lowering and raising, smooth and linear hoists.
#[test]
fn hoist_aware_stages_end_at_rest() {
    let (period, tau, v_f) = (3.0, 1.2, 0.3);
    for shape in [HoistShape::Smooth, HoistShape::Linear] {
        for (from, to) in [(0.3, 0.6), (0.6, 0.3)] {
            let mut p = TankParams::paper(1);
            p.cable_length = from;
            let hoist = Hoist {
                shape,
                ..Hoist::to(to)
            };
            let tank = HoistedTank::new(p.clone(), &hoist, period).unwrap();
            let fixed = residual_rows(
                &Plant::Tank(TankPlant::new(p)).linear().state_space(),
                tau,
                tank.states(),
            );
            for (t0, dv) in [(0.0, v_f), (period - tau, -v_f)] {
                let (t1, m) = (t0 + tau, tank.states());
                let mut residual = [0.0; 2];
                for (k, rows) in [stage_rows(&tank, t0, t1, m), fixed.clone()]
                    .iter()
                    .enumerate()
                {
                    let c = square_design(rows, tau, dv);
                    let acc = |t: f64| basis::eval(&c, (t - t0) / tau);
                    let x = rk4(&tank, t0, t1, &acc, 5_000);
                    residual[k] = x.amax();
                }
                assert!(
                    residual[0] <= 1e-8 * residual[1] && residual[1] > 1e-4,
                    "{shape:?} {from}->{to}, stage at {t0}: aware {:e}, fixed-length {:e}",
                    residual[0],
                    residual[1]
                );
            }
        }
    }
}

/// `plant.hoist` with `to` equal to the cable length is no hoist: the whole result, every
/// number of every design, baseline and sweep, is bit for bit the plant's without the field
/// (the result JSON as `results/` holds it, compared as text), on a tank and a pendulum,
/// whatever the window and the shape.
#[test]
fn a_hoist_to_the_cable_length_is_no_hoist() {
    let tank = r#""kind": "suspended_tank",
        "container": {"width": 0.25, "height": 0.5, "mass": 10.0, "inertia": 0.01},
        "liquid": {"depth": 0.025, "density": 1000.0}, "cable_length": 0.3, "modes": 2"#;
    let pendulum = r#""kind": "pendulum", "cable_length": 0.45, "damping_ratio": 0.02"#;
    let rest = r#""limits": {"distance": 0.6, "max_velocity": 0.3, "max_acceleration": 0.9},
        "designs": [{"label": "min", "smoothness": "smooth", "tau": "min"},
                    {"label": "robust", "smoothness": "semismooth", "extra_degrees": 2,
                     "tau": 1.4, "objective": {"kind": "derivative"}}],
        "baselines": ["zv", "ei"],
        "robustness": {"frequency": {"range": [-0.2, 0.2], "points": 5}}"#;
    let run = |plant: &str, hoist: &str| {
        let text = format!(r#"{{"name": "h", "plant": {{{plant}{hoist}}}, {rest}}}"#);
        let problem = psc::internals::problem::load_problem(&text).unwrap();
        let result = psc::internals::run::run_problem(&problem).unwrap();
        assert!(result.designs.iter().all(|d| d.coefficients.is_some()));
        psc::internals::report::to_json(&result, false).unwrap()
    };
    for (plant, l) in [(tank, "0.3"), (pendulum, "0.45")] {
        let plain = run(plant, "");
        for hoist in [
            format!(r#", "hoist": {{"to": {l}}}"#),
            format!(
                r#", "hoist": {{"to": {l}, "start": 0.25, "duration": 0.5, "shape": "linear"}}"#
            ),
        ] {
            assert_eq!(run(plant, &hoist), plain, "{plant} with {hoist}");
        }
    }
}
