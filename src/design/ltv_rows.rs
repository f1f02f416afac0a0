//! Exact rest rows of a linear time-varying plant (hoisting, issue 22 item 4).
//!
//! A stage [t₀, t₁] of length τ = t₁ − t₀ starts at rest, x(t₀) = 0, and is driven by
//! ü(t) = Σ_k c_k P̃_k((t − t₀)/τ) (the scaled Legendre basis of `command::basis`, as
//! `design::rows`). Its end state is linear in c:
//!
//!   x(t₁) = ∫_{t₀}^{t₁} Φ(t₁, t) b(t) ü(t) dt = R c,   R_{ik} = ∫ λ_i(t)ᵀ b(t) P̃_k dt,
//!
//! with λ_i(t) = Φ(t₁, t)ᵀ e_i the adjoint λ̇ = −A(t)ᵀ λ run backwards from the unit end
//! state e_i. Two routes compute R:
//! - [`Route::Adjoint`]: the 2N adjoint runs (side by side, the columns of one matrix ODE),
//!   the quadrature ∫ λᵀ b P̃_k carried as extra states of the same integration;
//! - [`Route::Direct`]: one forward run per basis function (again side by side).
//!
//! The integrator is Gauss–Legendre collocation (the s-stage implicit Runge–Kutta method of
//! order 2s, s = 8 by default) on a mesh whose intervals end at the plant's kinks (where the
//! jumps x⁺ = J x⁻ apply) and whose panels keep ρ̄ h ≤ 1 (ρ̄ the plant's `rate_bound`): its
//! local error is then far below 1e-16 relative. For a linear ODE each step is one linear
//! solve of size s·2N. Jumps at t₀ or t₁ themselves are not applied: the stage starts at
//! x(t₀⁺) and ends at x(t₁⁻) (J is invertible, so the rest conditions x(t₁) = 0 are the same
//! on either side).

use crate::command::basis;
use crate::plant::hoist::LtvModel;
use nalgebra::{DMatrix, DVector};

/// How finely the LTV integrator resolves a stage.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LtvOptions {
    /// Gauss–Legendre stages s (order 2s).
    pub stages: usize,
    /// The largest ρ̄ h of a panel.
    pub step: f64,
}

impl Default for LtvOptions {
    fn default() -> Self {
        LtvOptions {
            stages: 8,
            step: 1.0,
        }
    }
}

/// The rest rows R (2N × (m + 1)) of the stage [t₀, t₁] on `model`, by the adjoint route at
/// the default resolution: what a design uses.
pub fn stage_rows(model: &dyn LtvModel, t0: f64, t1: f64, m: usize) -> DMatrix<f64> {
    rows(model, (t0, t1), m, Route::Adjoint, LtvOptions::default())
}

/// Which of the two routes of the module docs computes R.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Route {
    /// 2N backward adjoint runs λ̇ = −Aᵀλ, λ(t₁) = e_i, and the quadrature of
    /// λ(t)ᵀ b(t) P̃_k((t − t₀)/τ) carried along.
    Adjoint,
    /// One forward run from rest per basis function: column k is x(t₁) for
    /// ü = P̃_k((t − t₀)/τ).
    Direct,
}

/// The rest rows R (2N × (m + 1)) of the stage [t₀, t₁] by `route` at resolution `opts`.
pub fn rows(
    model: &dyn LtvModel,
    (t0, t1): (f64, f64),
    m: usize,
    route: Route,
    opts: LtvOptions,
) -> DMatrix<f64> {
    match route {
        Route::Adjoint => adjoint_rows(model, t0, t1, m, opts),
        Route::Direct => direct_rows(model, t0, t1, m, opts),
    }
}

/// [`Route::Adjoint`].
fn adjoint_rows(
    model: &dyn LtvModel,
    t0: f64,
    t1: f64,
    m: usize,
    opts: LtvOptions,
) -> DMatrix<f64> {
    let n = model.states();
    let tab = Tableau::gauss(opts.stages);
    let tau = t1 - t0;
    // Λ(t) = Φ(t₁, t)ᵀ (column i: λ_i); Q = ∫_t^{t₁} P̃(t') b(t')ᵀ Λ(t') dt' = Rᵀ so far.
    let mut lam = DMatrix::identity(n, n);
    let mut q = DMatrix::zeros(m + 1, n);
    let mut vals = vec![0.0; m + 1];
    let zero = DMatrix::zeros(n, n);
    for iv in intervals(model, t0, t1, opts).iter().rev() {
        if iv.jump_after
            && let Some(j) = model.jump(iv.b)
        {
            lam = j.transpose() * lam;
        }
        let h = (iv.b - iv.a) / iv.panels as f64;
        for p in (0..iv.panels).rev() {
            // Reversed time σ from the panel's end: t = end − c_i h, dΛ/dσ = A(t)ᵀ Λ.
            let end = if p + 1 == iv.panels {
                iv.b
            } else {
                iv.a + (p + 1) as f64 * h
            };
            let nodes: Vec<(DMatrix<f64>, DVector<f64>)> = tab
                .c
                .iter()
                .map(|c| model.state_space(end - c * h))
                .collect();
            let at: Vec<DMatrix<f64>> = nodes.iter().map(|(a, _)| a.transpose()).collect();
            let forcing = vec![zero.clone(); tab.c.len()];
            let (next, stages) = tab.step(&at, &forcing, h, &lam);
            for (i, (x, (_, b))) in stages.iter().zip(&nodes).enumerate() {
                basis::values_into((end - tab.c[i] * h - t0) / tau, &mut vals);
                let btl = b.transpose() * x; // 1 × n
                for (k, pk) in vals.iter().enumerate() {
                    let f = h * tab.b[i] * pk;
                    for col in 0..n {
                        q[(k, col)] += f * btl[col];
                    }
                }
            }
            lam = next;
        }
    }
    q.transpose()
}

/// [`Route::Direct`].
fn direct_rows(model: &dyn LtvModel, t0: f64, t1: f64, m: usize, opts: LtvOptions) -> DMatrix<f64> {
    let tau = t1 - t0;
    let mut vals = vec![0.0; m + 1];
    let forcing = |t: f64, b: &DVector<f64>| {
        basis::values_into((t - t0) / tau, &mut vals);
        b * nalgebra::RowDVector::from_row_slice(&vals)
    };
    march(
        model,
        t0,
        t1,
        DMatrix::zeros(model.states(), m + 1),
        forcing,
        opts,
    )
}

/// The states x(t₀ + kτ/K), k = 1..=K (K = `samples`), of the stage [t₀, t₁] from rest as
/// rows in c (2N × (m + 1) each), ü = Σ_k c_k P̃_k((t − t₀)/τ): the direct route marched from
/// sample to sample (a kink at a sample time jumps there, before the sample is taken).
pub fn sampled_rows(
    model: &dyn LtvModel,
    (t0, t1): (f64, f64),
    m: usize,
    samples: usize,
) -> Vec<DMatrix<f64>> {
    let tau = t1 - t0;
    let opts = LtvOptions::default();
    let kinks = model.kinks();
    let mut vals = vec![0.0; m + 1];
    let mut x = DMatrix::zeros(model.states(), m + 1);
    let mut out = Vec::with_capacity(samples);
    let mut a = t0;
    for k in 1..=samples {
        let b = if k == samples {
            t1
        } else {
            t0 + tau * k as f64 / samples as f64
        };
        let forcing = |t: f64, bt: &DVector<f64>| {
            basis::values_into((t - t0) / tau, &mut vals);
            bt * nalgebra::RowDVector::from_row_slice(&vals)
        };
        x = march(model, a, b, x, forcing, opts);
        if k < samples
            && kinks.contains(&b)
            && let Some(j) = model.jump(b)
        {
            x = j * x;
        }
        out.push(x.clone());
        a = b;
    }
    out
}

/// x(t₁) of ẋ = A(t) x + b(t) ü(t) from x(t₀) = `x0`: the LTV integrator on its own (ü must
/// be smooth between t₀, t₁ and the plant's kinks for the full order).
pub fn propagate(
    model: &dyn LtvModel,
    t0: f64,
    t1: f64,
    x0: &DVector<f64>,
    acc: &dyn Fn(f64) -> f64,
    opts: LtvOptions,
) -> DVector<f64> {
    let forcing =
        |t: f64, b: &DVector<f64>| DMatrix::from_column_slice(b.len(), 1, (b * acc(t)).as_slice());
    march(
        model,
        t0,
        t1,
        DMatrix::from_column_slice(x0.len(), 1, x0.as_slice()),
        forcing,
        opts,
    )
    .column(0)
    .into()
}

/// Ẋ = A(t) X + F(t, b(t)) forward over [t₀, t₁], X(t₀) = `x`, jumps applied at inner kinks.
fn march(
    model: &dyn LtvModel,
    t0: f64,
    t1: f64,
    mut x: DMatrix<f64>,
    mut forcing: impl FnMut(f64, &DVector<f64>) -> DMatrix<f64>,
    opts: LtvOptions,
) -> DMatrix<f64> {
    let tab = Tableau::gauss(opts.stages);
    for iv in intervals(model, t0, t1, opts) {
        let h = (iv.b - iv.a) / iv.panels as f64;
        for p in 0..iv.panels {
            let start = iv.a + p as f64 * h;
            let mut a = Vec::with_capacity(tab.c.len());
            let mut f = Vec::with_capacity(tab.c.len());
            for c in &tab.c {
                let t = start + c * h;
                let (ai, bi) = model.state_space(t);
                f.push(forcing(t, &bi));
                a.push(ai);
            }
            x = tab.step(&a, &f, h, &x).0;
        }
        if iv.jump_after
            && let Some(j) = model.jump(iv.b)
        {
            x = j * x;
        }
    }
    x
}

/// One interval of the mesh between consecutive kinks (or the stage's ends).
struct Interval {
    a: f64,
    b: f64,
    panels: usize,
    /// Whether `b` is a kink inside the stage (its jump applies there).
    jump_after: bool,
}

/// [t₀, t₁] cut at the plant's kinks inside it, each piece in equal panels with ρ̄ h ≤ step
/// (ρ̄ sampled at 5 interior points; at least 2 panels a piece).
fn intervals(model: &dyn LtvModel, t0: f64, t1: f64, opts: LtvOptions) -> Vec<Interval> {
    let mut cuts: Vec<f64> = model
        .kinks()
        .into_iter()
        .filter(|&k| k > t0 && k < t1)
        .collect();
    cuts.sort_by(f64::total_cmp);
    cuts.dedup();
    let mut ends = vec![t0];
    ends.extend(&cuts);
    ends.push(t1);
    ends.windows(2)
        .enumerate()
        .map(|(i, w)| {
            let (a, b) = (w[0], w[1]);
            let rho = (0..5)
                .map(|k| model.rate_bound(a + (k as f64 + 0.5) / 5.0 * (b - a)))
                .fold(0.0, f64::max);
            let panels = ((rho * (b - a) / opts.step).ceil() as usize).max(2);
            Interval {
                a,
                b,
                panels,
                jump_after: i < cuts.len(),
            }
        })
        .collect()
}

/// A Gauss–Legendre Butcher tableau: nodes c, weights b, a_ij = ∫₀^{c_i} ℓ_j (ℓ_j the
/// Lagrange polynomials on c).
struct Tableau {
    c: Vec<f64>,
    b: Vec<f64>,
    a: DMatrix<f64>,
}

impl Tableau {
    fn gauss(s: usize) -> Tableau {
        let (c, b) = basis::gauss_legendre01(s);
        // ∫₀^{c_i} ℓ_j by s-point Gauss on [0, c_i] (exact: ℓ_j has degree s − 1).
        let a = DMatrix::from_fn(s, s, |i, j| {
            c.iter()
                .zip(&b)
                .map(|(x, w)| {
                    let tau = c[i] * x;
                    let lj: f64 = (0..s)
                        .filter(|&k| k != j)
                        .map(|k| (tau - c[k]) / (c[j] - c[k]))
                        .product();
                    c[i] * w * lj
                })
                .sum()
        });
        Tableau { c, b, a }
    }

    /// One step of Ẋ = A_i X + F_i (A_i, F_i at the nodes) over h from X₀: the stage
    /// derivatives K solve K_i − h Σ_j a_ij A_i K_j = A_i X₀ + F_i. Returns X₁ and the stage
    /// values X₀ + h Σ_j a_ij K_j.
    fn step(
        &self,
        a: &[DMatrix<f64>],
        f: &[DMatrix<f64>],
        h: f64,
        x0: &DMatrix<f64>,
    ) -> (DMatrix<f64>, Vec<DMatrix<f64>>) {
        let s = self.c.len();
        let (n, cols) = x0.shape();
        let mut g = DMatrix::zeros(s * n, s * n);
        let mut rhs = DMatrix::zeros(s * n, cols);
        for i in 0..s {
            for j in 0..s {
                let mut block = &a[i] * (-h * self.a[(i, j)]);
                if i == j {
                    for d in 0..n {
                        block[(d, d)] += 1.0;
                    }
                }
                g.view_mut((i * n, j * n), (n, n)).copy_from(&block);
            }
            rhs.view_mut((i * n, 0), (n, cols))
                .copy_from(&(&a[i] * x0 + &f[i]));
        }
        let k = g
            .lu()
            .solve(&rhs)
            .expect("the collocation matrix is regular for ρ̄h ≤ 1");
        let block = |j: usize| k.view((j * n, 0), (n, cols));
        let mut x1 = x0.clone();
        for j in 0..s {
            x1 += block(j) * (h * self.b[j]);
        }
        let stages = (0..s)
            .map(|i| {
                let mut x = x0.clone();
                for j in 0..s {
                    x += block(j) * (h * self.a[(i, j)]);
                }
                x
            })
            .collect();
        (x1, stages)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::design::rows::residual_rows;
    use crate::plant::hoist::{Hoist, HoistProfile, HoistShape, HoistedPendulum, HoistedTank};
    use crate::plant::{LinearModel, Plant, TankParams, TankPlant};

    /// Rows agree to `tol` relative to each row's largest entry.
    fn assert_rows_close(a: &DMatrix<f64>, b: &DMatrix<f64>, tol: f64, what: &str) {
        assert_eq!(a.shape(), b.shape());
        for i in 0..a.nrows() {
            let scale = a.row(i).amax().max(b.row(i).amax());
            let diff = (a.row(i) - b.row(i)).amax();
            assert!(
                diff <= tol * scale,
                "{what}: row {i}: {diff:e} of {scale:e}"
            );
        }
    }

    /// Two different resolutions (stages and steps), so the two routes share no discretisation.
    const COARSE: LtvOptions = LtvOptions {
        stages: 7,
        step: 0.8,
    };

    fn tank(modes: usize, zeta: f64, hoist: Hoist, period: f64) -> HoistedTank {
        let mut p = TankParams::paper(modes);
        p.damping_ratio = zeta;
        HoistedTank::new(p, &hoist, period).unwrap()
    }

    /// The adjoint rows equal direct integration of each basis function to 1e-12: tanks and
    /// pendulums, lowering and raising, smooth and linear hoists (the linear one with its
    /// kinks, and so the tank's jumps, inside the stage), acceleration and deceleration stages.
    #[test]
    fn adjoint_rows_match_direct_rows() {
        let period = 3.2;
        let cases = [HoistShape::Smooth, HoistShape::Linear]
            .into_iter()
            .flat_map(|shape| [(0.3, 0.6, shape), (0.6, 0.3, shape)]);
        for (from, to, shape) in cases {
            let hoist = Hoist {
                shape,
                ..Hoist::to(to)
            }
            .with_window(0.1, 0.8);
            let mut p = TankParams::paper(2);
            p.cable_length = from;
            p.damping_ratio = 0.02;
            let tank = HoistedTank::new(p, &hoist, period).unwrap();
            let pend = HoistedPendulum {
                gravity: 9.81,
                damping_ratio: 0.03,
                hoist: hoist.profile(from, period).unwrap(),
            };
            let models: [&dyn LtvModel; 2] = [&tank, &pend];
            for model in models {
                for (stage, m) in [((0.0, 1.3), 10), ((period - 1.3, period), 12)] {
                    let adj = rows(model, stage, m, Route::Adjoint, LtvOptions::default());
                    let dir = rows(model, stage, m, Route::Direct, COARSE);
                    assert_rows_close(&adj, &dir, 1e-12, &format!("{shape:?} {from}->{to}"));
                }
            }
        }
    }

    /// At a zero-rate hoist the LTV rows are today's exact rows of `design::rows` for the same
    /// plant (closed form for undamped tanks, quadrature for damped ones; a single mode for
    /// the pendulum), also for a stage that does not start at t = 0.
    #[test]
    fn zero_rate_rows_are_todays_rows() {
        let (tau, m) = (1.37, 12);
        for (modes, zeta) in [(3usize, 0.0), (2, 0.05)] {
            let mut p = TankParams::paper(modes);
            p.damping_ratio = zeta;
            let ss = Plant::Tank(TankPlant::new(p.clone()))
                .linear()
                .state_space();
            let exact = residual_rows(&ss, tau, m);
            let hoisted = HoistedTank {
                params: p.clone(),
                hoist: HoistProfile::constant(p.cable_length),
            };
            for t0 in [0.0, 0.9] {
                let rows = stage_rows(&hoisted, t0, t0 + tau, m);
                assert_rows_close(&rows, &exact, 1e-12, &format!("tank n={modes} t0={t0}"));
            }
        }
        let (g, l, zeta): (f64, f64, f64) = (9.81, 0.45, 0.04);
        let w = (g / l).sqrt();
        let ss = LinearModel {
            m: DMatrix::from_element(1, 1, l),
            c: DMatrix::from_element(1, 1, 2.0 * zeta * w * l),
            k: DMatrix::from_element(1, 1, g),
            b: DVector::from_element(1, 1.0),
        }
        .state_space();
        let pend = HoistedPendulum {
            gravity: g,
            damping_ratio: zeta,
            hoist: HoistProfile::constant(l),
        };
        let rows = stage_rows(&pend, 0.4, 0.4 + tau, m);
        assert_rows_close(&rows, &residual_rows(&ss, tau, m), 1e-12, "pendulum");
    }

    /// Sampled LTV states: at a zero-rate hoist they are the time-invariant samples of
    /// `peak_elevation::stage_states` (a second marching scheme, modal or matrix-exponential
    /// panels) to 1e-12, and on a linear hoist with kinks inside the stage (the tank's jumps,
    /// one of them at a sample time) each sample times c is the forward propagation of that
    /// command to the sample time, and the last sample is the adjoint rows.
    #[test]
    fn sampled_rows_are_the_states_along_the_stage() {
        use crate::design::objectives::stage_states;
        let (tau, m, k) = (1.2, 9, 24);
        let mut p = TankParams::paper(2);
        p.damping_ratio = 0.02;
        let ss = Plant::Tank(TankPlant::new(p.clone()))
            .linear()
            .state_space();
        let lti = stage_states(&ss, tau, k, m);
        let fixed = HoistedTank {
            params: p.clone(),
            hoist: HoistProfile::constant(p.cable_length),
        };
        for (a, b) in sampled_rows(&fixed, (0.3, 0.3 + tau), m, k).iter().zip(&lti) {
            assert_rows_close(a, b, 1e-12, "zero-rate samples");
        }
        // kinks at 0.25·3 = 0.75 s (a sample time: 0.75 = 0.15 + 12·0.05) and 1.5 s (after)
        let hoist = Hoist {
            to: 0.5,
            start: 0.25,
            duration: 0.25,
            shape: HoistShape::Linear,
        };
        let model = tank(2, 0.0, hoist, 3.0);
        let (t0, t1) = (0.15, 0.15 + tau);
        let c = [0.25, -0.2, 0.1, 0.12, -0.08, 0.05, 0.02, -0.01, 0.005, 0.002];
        let acc = |t: f64| basis::eval(&c, (t - t0) / tau);
        let samples = sampled_rows(&model, (t0, t1), m, k);
        let cv = DVector::from_column_slice(&c);
        for (i, x) in samples.iter().enumerate() {
            let t = t0 + tau * (i + 1) as f64 / k as f64;
            let mut direct = propagate(&model, t0, t, &DVector::zeros(6), &acc, LtvOptions::default());
            if (t - 0.75).abs() < 1e-12 {
                direct = model.jump(0.75).unwrap() * direct;
            }
            let got = x * &cv;
            let scale = direct.amax().max(1e-300);
            assert!((got - &direct).amax() <= 1e-11 * scale, "sample {i} at t = {t}");
        }
        let adj = stage_rows(&model, t0, t1, m);
        assert_rows_close(&samples[k - 1], &adj, 1e-11, "last sample");
    }

    /// The rows are the end state of the command they describe: R c against the integrator
    /// driven by ü = Σ c_k P̃_k on a lowering tank with a linear hoist (jumps inside).
    #[test]
    fn rows_times_coefficients_is_the_end_state() {
        let hoist = Hoist {
            to: 0.5,
            start: 0.0,
            duration: 0.5,
            shape: HoistShape::Linear,
        };
        let model = tank(2, 0.0, hoist, 3.0);
        let (t0, t1) = (0.0, 1.2);
        let c = [0.4, -0.3, 0.2, 0.15, -0.1, 0.05, 0.02];
        let rows = stage_rows(&model, t0, t1, c.len() - 1);
        let acc = |t: f64| basis::eval(&c, (t - t0) / (t1 - t0));
        let x0 = DVector::zeros(model.states());
        let x = propagate(&model, t0, t1, &x0, &acc, COARSE);
        let rc = &rows * DVector::from_row_slice(&c);
        assert!((&rc - &x).amax() <= 1e-12 * x.amax(), "{rc} vs {x}");
    }
}
