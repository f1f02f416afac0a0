//! Objectives: what the free coefficients are spent on. Each adds variables, rows, cones and
//! quadratic terms to the same program; the exact rows and |ü| ≤ a_max are added by the caller.
//!
//! Shared pieces: [`eq25_weighted`] (the paper's Eq.-25 weighting of a block of state rows),
//! [`perturbed_tank`] (the tank rebuilt with relative depth / cable changes),
//! [`undamped_modes`] and [`mode_integrals`] (closed-form modal residuals and their frequency
//! derivatives, by Gauss–Legendre quadrature in the Legendre basis).

use super::DesignContext;
use super::program::{self, NormRow, Program, Row};
use super::rows;
use crate::command::basis;
use crate::plant::{Plant, StateSpace, TankParams, TankPlant};
use crate::problem::ObjectiveSpec;
use nalgebra::{DMatrix, DVector};
use std::sync::Mutex;

pub trait Objective: Sync {
    /// Name written into results, e.g. `"energy"`.
    fn name(&self) -> String;
    /// Adds the objective's terms to the program (variables 0..=m are the coefficients c).
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String>;
    /// Equality rows beyond the exact PSC rows (e.g. zero-derivative rows).
    fn extra_equalities(&self, _ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        None
    }
    /// The measure the objective minimises, evaluated on a coefficient vector (SI units).
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64;
    /// Appended to the reason when the program is infeasible: which of the objective's own
    /// rows or cones made it so (None: the objective adds no hard constraint).
    fn infeasible_hint(&self, _ctx: &DesignContext) -> Option<String> {
        None
    }
}

// ---------------------------------------------------------------------------------------
// Shared helpers.

/// Eq. 25 weighting of a block of state rows B (2N × (m+1), state x = [Θ; Θ̇]): row i becomes
/// w_i·B_i and row N+i becomes (w_i/ω_n,i)·B_{N+i}, so that for the state x = B c the paper's
/// vibration amplitude is Σ_i ‖((Wx)_i, (Wx)_{N+i})‖₂ ([`eq25_amplitude`]).
pub fn eq25_weighted(block: &DMatrix<f64>, weights: &[f64], freqs: &[f64]) -> DMatrix<f64> {
    let n = weights.len();
    assert_eq!(block.nrows(), 2 * n, "state block has 2N rows");
    let mut out = block.clone();
    for i in 0..n {
        out.row_mut(i).scale_mut(weights[i]);
        out.row_mut(n + i).scale_mut(weights[i] / freqs[i]);
    }
    out
}

/// Σ_i ‖(v_i, v_{N+i})‖₂ of an Eq.-25-weighted state v (2N entries): Vib.Amp of Eq. 25.
pub fn eq25_amplitude(weighted: &[f64]) -> f64 {
    let n = weighted.len() / 2;
    (0..n).map(|i| weighted[i].hypot(weighted[n + i])).sum()
}

/// The tank rebuilt with depth h(1 + depth) and cable length l(1 + cable) (relative changes).
pub fn perturbed_tank(t: &TankPlant, depth: f64, cable: f64) -> Plant {
    let mut p = t.params.clone();
    p.depth *= 1.0 + depth;
    p.cable_length *= 1.0 + cable;
    Plant::Tank(TankPlant::new(p))
}

/// Acceleration-stage residual state of TORB: a_max held for v_f/a_max seconds from rest.
fn torb_stage_state(ss: &StateSpace, ctx: &DesignContext) -> DVector<f64> {
    let a = ctx.limits.max_acceleration;
    let t1 = ctx.limits.max_velocity / a;
    rows::residual_rows(ss, t1, 0).column(0) * a
}

pub use crate::design::rows::mode_integrals;
pub use crate::plant::{UndampedModes, undamped_modes};

/// Rows (ψ(τ), ψ̇(τ)/ω) (2 × (m+1)) of one undamped mode ψ̈ + ω²ψ = p ü after the
/// acceleration stage; its norm is the mode's residual amplitude.
pub fn modal_residual_rows(omega: f64, p: f64, tau: f64, m: usize) -> DMatrix<f64> {
    let (i0, _) = mode_integrals(omega, tau, m);
    DMatrix::from_fn(2, m + 1, |r, j| {
        p / omega * if r == 0 { i0[j].im } else { i0[j].re }
    })
}

/// ω_k ∂x(τ)/∂ω_k of the acceleration-stage residual state x = [Θ; Θ̇] for every undamped
/// mode k (mode shapes and participations held fixed), unweighted, 2N × (m+1) each. With
/// Θ = Φψ the block is [Φ_k ω∂ψ_k/∂ω; Φ_k ω∂ψ̇_k/∂ω] where ω∂ψ/∂ω = p(Im I' − Im I/ω) and
/// ω∂ψ̇/∂ω = p ω Re I' ([`mode_integrals`]): dimensionless per relative frequency change.
pub fn frequency_derivative_rows(plant: &Plant, tau: f64, m: usize) -> Vec<DMatrix<f64>> {
    let modes = undamped_modes(plant);
    let n = modes.omega.len();
    (0..n)
        .map(|k| {
            let (w, p) = (modes.omega[k], modes.participation[k]);
            let (i0, i1) = mode_integrals(w, tau, m);
            let mut block = DMatrix::zeros(2 * n, m + 1);
            for j in 0..=m {
                let dpsi = p * (i1[j].im - i0[j].im / w);
                let dvel = p * w * i1[j].re;
                for i in 0..n {
                    let phi = modes.shapes[(i, k)];
                    block[(i, j)] = phi * dpsi;
                    block[(n + i, j)] = phi * dvel;
                }
            }
            block
        })
        .collect()
}

/// A tank parameter whose relative sensitivity the derivative objective may minimise.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum TankParameter {
    Depth,
    CableLength,
}

/// Relative FD step of the depth / cable-length sensitivities.
const FD_STEP: f64 = 1e-5;

/// p ∂x(τ)/∂p (p = depth or cable length, so per relative change) of the acceleration-stage
/// residual state of a tank: central difference with relative step 1e-5 of the residual rows
/// of the rebuilt tanks, unweighted (2N × (m+1)).
pub fn parameter_derivative_rows(
    t: &TankPlant,
    parameter: TankParameter,
    tau: f64,
    m: usize,
) -> DMatrix<f64> {
    let at = |f: f64| {
        let plant = match parameter {
            TankParameter::Depth => perturbed_tank(t, f, 0.0),
            TankParameter::CableLength => perturbed_tank(t, 0.0, f),
        };
        rows::residual_rows(&plant.linear().state_space(), tau, m)
    };
    (at(FD_STEP) - at(-FD_STEP)) / (2.0 * FD_STEP)
}

fn stack_rows(blocks: &[DMatrix<f64>], cols: usize) -> DMatrix<f64> {
    let total = blocks.iter().map(|b| b.nrows()).sum();
    let mut out = DMatrix::zeros(total, cols);
    let mut r = 0;
    for b in blocks {
        out.view_mut((r, 0), b.shape()).copy_from(b);
        r += b.nrows();
    }
    out
}

/// Adds xᵀ G x (G symmetric, over the coefficients) to the objective, scaled to unit max entry.
fn add_gram(prog: &mut Program, g: &DMatrix<f64>) {
    let amax = g.amax();
    if amax == 0.0 {
        return;
    }
    for i in 0..g.nrows() {
        for j in i..g.ncols() {
            let v = 2.0 * g[(i, j)] / amax;
            if v != 0.0 {
                prog.add_quadratic(i, j, v);
            }
        }
    }
}

fn sparse_row(row: impl Iterator<Item = f64>) -> Vec<(usize, f64)> {
    row.enumerate().filter(|(_, v)| *v != 0.0).collect()
}

fn dot(row: impl Iterator<Item = f64>, c: &[f64]) -> f64 {
    row.zip(c).map(|(a, b)| a * b).sum()
}

/// Coefficients beyond the minimal count of the exact rows.
fn free_coefficients(ctx: &DesignContext) -> usize {
    (ctx.degree + 1).saturating_sub(rows::minimal_coefficients(
        ctx.plant.coordinates(),
        ctx.smoothness,
    ))
}

fn needs_tank<'a>(ctx: &'a DesignContext, kind: &str) -> Result<&'a TankPlant, String> {
    match ctx.plant {
        Plant::Tank(t) => Ok(t),
        _ => Err(format!("objective `{kind}` needs a suspended_tank plant")),
    }
}

// ---------------------------------------------------------------------------------------
// Energy.

/// Minimise ∫₀^τ ü² dt (m²/s³) or ∫₀^τ (dü/dt)² dt (m²/s⁵): the gentlest command that meets the rows.
pub struct Energy {
    pub jerk: bool,
}

impl Energy {
    /// Gram matrix G with ∫ (measure)² dt = cᵀ G c.
    fn gram(&self, ctx: &DesignContext) -> DMatrix<f64> {
        let m = ctx.degree;
        if !self.jerk {
            let d = basis::gram_diagonal(m);
            return DMatrix::from_fn(
                m + 1,
                m + 1,
                |i, j| if i == j { ctx.tau * d[i] } else { 0.0 },
            );
        }
        // ∫₀^τ (dü/dt)² dt = (1/τ) ∫₀¹ (Σ c_j P̃_j'(s))² ds, exact with m + 1 Gauss nodes.
        let (x, w) = basis::gauss_legendre01(m + 1);
        let mut g = DMatrix::zeros(m + 1, m + 1);
        for (xk, wk) in x.iter().zip(&w) {
            let d = basis::derivatives(*xk, m);
            for i in 0..=m {
                for j in 0..=m {
                    g[(i, j)] += wk * d[i] * d[j] / ctx.tau;
                }
            }
        }
        g
    }
}

impl Objective for Energy {
    fn name(&self) -> String {
        if self.jerk {
            "energy (integral of jerk squared)".into()
        } else {
            "energy (integral of acceleration squared)".into()
        }
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        add_gram(prog, &self.gram(ctx));
        Ok(())
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        let g = self.gram(ctx);
        let cv = DVector::from_column_slice(c);
        (cv.transpose() * g * &cv)[0]
    }
}

const ACCELERATION_ENERGY: Energy = Energy { jerk: false };

// ---------------------------------------------------------------------------------------
// Derivative.

/// Residual sensitivity: D stacks the derivative blocks of the acceleration-stage residual
/// state with respect to
/// - `"frequencies"` (default): every coupled undamped mode's ω_k, analytic and scaled by ω_k
///   ([`frequency_derivative_rows`]);
/// - `"depth"`, `"cable_length"` (tanks): central differences of the rebuilt tank's residual
///   rows, scaled by the nominal value ([`parameter_derivative_rows`]);
///
/// each block weighted by Eq. 25 of the nominal plant (W). The program minimises ‖W D c‖₂²
/// (a QP: same minimiser as the norm); the measure is ‖W D c‖₂ (dimensionless, like Eq. 25
/// per relative parameter change). With `as_rows`, W D c = 0 become equality rows and the
/// remaining freedom minimises ∫ü².
///
/// On the exact rows the nominal residual is zero, so the depth and cable derivatives are
/// combinations of the frequency derivatives there; as equality rows the stack is reduced to
/// its independent conditions on the free coefficients (SVD of W D Z with each block scaled to
/// unit max, Z the null space of the exact rows, singular values below 1e-8 of the largest
/// dropped).
pub struct Derivative {
    pub parameters: Vec<String>,
    pub as_rows: bool,
}

/// Zero-derivative conditions reduced to independent rows on the free coefficients.
struct DerivativeConditions {
    rows: DMatrix<f64>,
    /// Independent conditions (the rank of W D on the null space of the exact rows).
    independent: usize,
    /// Whether W D c = 0 can hold on the exact rows at all (rank of [W D Z, W D c_p]).
    consistent: bool,
    free: usize,
}

impl Derivative {
    /// The Eq.-25-weighted derivative blocks W D_b (2N × (m+1) each), in the order of
    /// `parameters` (frequencies: one block per mode).
    pub fn weighted_blocks(&self, ctx: &DesignContext) -> Result<Vec<DMatrix<f64>>, String> {
        let (weights, freqs) = (ctx.plant.vib_weights(), ctx.plant.vib_frequencies());
        let mut blocks = Vec::new();
        for p in &self.parameters {
            match p.as_str() {
                "frequencies" => {
                    blocks.extend(frequency_derivative_rows(ctx.plant, ctx.tau, ctx.degree))
                }
                "depth" | "cable_length" => {
                    let t = needs_tank(ctx, "derivative")?;
                    let which = if p == "depth" {
                        TankParameter::Depth
                    } else {
                        TankParameter::CableLength
                    };
                    blocks.push(parameter_derivative_rows(t, which, ctx.tau, ctx.degree));
                }
                other => return Err(format!("unknown derivative parameter `{other}`")),
            }
        }
        Ok(blocks
            .iter()
            .map(|b| eq25_weighted(b, &weights, &freqs))
            .collect())
    }

    /// W D: the weighted blocks stacked.
    pub fn weighted_rows(&self, ctx: &DesignContext) -> Result<DMatrix<f64>, String> {
        Ok(stack_rows(&self.weighted_blocks(ctx)?, ctx.degree + 1))
    }

    fn conditions(&self, ctx: &DesignContext) -> Option<DerivativeConditions> {
        // W D c = 0 is homogeneous: blocks scaled to unit max keep its solution set and stop
        // the small blocks of the higher modes from passing for rank deficiency in the SVD
        // below (per block, not per row, so that finite-difference noise is not amplified).
        let blocks: Vec<DMatrix<f64>> = self
            .weighted_blocks(ctx)
            .ok()?
            .into_iter()
            .map(|b| {
                let a = b.amax();
                if a > 0.0 { b / a } else { b }
            })
            .collect();
        let d = stack_rows(&blocks, ctx.degree + 1);
        let ex = rows::exact_rows(
            ctx.ss,
            ctx.tau,
            ctx.smoothness,
            ctx.degree,
            ctx.limits.max_velocity,
        );
        let (cp, z) = program::eliminate(&ex.matrix, &ex.rhs, 1e-9 * (1.0 + ex.rhs.amax())).ok()?;
        let free = z.ncols();
        let dz = &d * &z;
        let dcp = &d * &cp;
        let svd = dz.svd(true, false);
        let u = svd.u.as_ref().expect("requested U");
        let smax = svd.singular_values.max();
        let keep: Vec<usize> = (0..svd.singular_values.len())
            .filter(|&i| smax > 0.0 && svd.singular_values[i] > 1e-8 * smax)
            .collect();
        let mut rows_out = Vec::new();
        let mut reached = DVector::zeros(d.nrows());
        for &i in &keep {
            let ui = u.column(i);
            reached += ui * ui.dot(&dcp);
            rows_out.push(ui.transpose() * &d);
        }
        let unreached = &dcp - reached;
        let scale = d.norm() * cp.norm();
        let consistent = unreached.norm() <= 1e-8 * scale.max(f64::MIN_POSITIVE);
        if !consistent {
            // A condition the free coefficients cannot reach: as an equality row it makes the
            // stacked system dependent or contradictory, and the program reports infeasible.
            rows_out.push(unreached.transpose() * &d);
        }
        let nr = rows_out.len();
        let mut m = DMatrix::zeros(nr, ctx.degree + 1);
        for (k, r) in rows_out.iter().enumerate() {
            let a = r.amax();
            m.set_row(k, &(r / if a > 0.0 { a } else { 1.0 }));
        }
        Some(DerivativeConditions {
            rows: m,
            independent: keep.len(),
            consistent,
            free,
        })
    }
}

impl Objective for Derivative {
    fn name(&self) -> String {
        let what = self.parameters.join(", ");
        if self.as_rows {
            format!(
                "derivative rows (zero Eq.-25-weighted residual derivative w.r.t. {what}), then integral of acceleration squared"
            )
        } else {
            format!(
                "derivative (minimise the Eq.-25-weighted residual derivative norm w.r.t. {what})"
            )
        }
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        let d = self.weighted_rows(ctx)?; // also reports a parameter this plant lacks
        if self.as_rows {
            return ACCELERATION_ENERGY.build(ctx, prog);
        }
        add_gram(prog, &(d.transpose() * &d));
        Ok(())
    }
    fn extra_equalities(&self, ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        if !self.as_rows {
            return None;
        }
        let c = self.conditions(ctx)?;
        let n = c.rows.nrows();
        (n > 0).then(|| (c.rows, DVector::zeros(n)))
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        match self.weighted_rows(ctx) {
            Ok(d) => (d * DVector::from_column_slice(c)).norm(),
            Err(_) => f64::NAN,
        }
    }
    fn infeasible_hint(&self, ctx: &DesignContext) -> Option<String> {
        if !self.as_rows {
            return None;
        }
        let what = self.parameters.join(", ");
        let a_max = ctx.limits.max_acceleration;
        let tau = super::fmt_s(ctx.tau);
        Some(match self.conditions(ctx) {
            Some(c) if !c.consistent => format!(
                "the zero-derivative rows ({what}) cannot all hold at tau = {tau} s: on the {} free coefficients only {} independent conditions are reachable (singular values above 1e-8 of the largest) and the rest are not; add extra_degrees, lengthen tau, or set as_rows: false to minimise the derivative instead",
                c.free, c.independent
            ),
            Some(c) => format!(
                "the zero-derivative rows ({what}: {} independent conditions on {} free coefficients) are infeasible under |ü| ≤ a_max = {a_max} m/s² at tau = {tau} s; lengthen tau, add extra_degrees or set as_rows: false",
                c.independent, c.free
            ),
            None => format!(
                "the zero-derivative rows ({what}) are infeasible with the exact rows at tau = {tau} s ({} free coefficients)",
                free_coefficients(ctx)
            ),
        })
    }
}

// ---------------------------------------------------------------------------------------
// Fictitious frequencies.

/// Zero (or bounded) residual at fictitious frequencies ω_k(1 ± Δ) next to each chosen
/// undamped mode k (0-based index into the ascending coupled modes; default all): the
/// single-mode residual (ψ, ψ̇/ω') of the modal coordinate with that frequency and the same
/// participation p_k ([`modal_residual_rows`]).
///
/// `v_tol = 0`: 4 equality rows per mode (needs extra_degrees ≥ 4·modes). `v_tol > 0`: one
/// second-order cone per fictitious frequency, ‖(ψ, ψ̇/ω')‖ ≤ v_tol·V_ref, with V_ref the
/// same mode's residual amplitude under the TORB-like reference — a_max held for v_f/a_max
/// seconds from rest: V_ref = |p| a_max · 2|sin(ω'v_f/(2a_max))| / ω'², floored at 10% of
/// its envelope 2|p|a_max/ω'² (the worst phase). The floor matters: with v_f/a_max = 1/3 s
/// the reference stage cancels ω' = 6π ≈ 18.85 rad/s, which is 1.1 ω of the paper tank's
/// third mode (n = 5, h/W = 0.1), and an unfloored reference there would turn that cone into
/// an equality. The remaining freedom minimises ∫ü². The measure is the largest
/// residual amplitude at the fictitious frequencies relative to V_ref.
pub struct Fictitious {
    pub delta: f64,
    pub modes: Option<Vec<usize>>,
    pub v_tol: f64,
}

/// Floor of V_ref relative to its envelope (see [`Fictitious`]).
const REFERENCE_FLOOR: f64 = 0.1;

struct FictitiousTarget {
    mode: usize,
    omega: f64,
    v_ref: f64,
    /// (ψ, ψ̇/ω') rows, 2 × (m+1).
    rows: DMatrix<f64>,
}

impl Fictitious {
    fn chosen(&self, n: usize) -> Vec<usize> {
        self.modes.clone().unwrap_or_else(|| (0..n).collect())
    }

    fn targets(&self, ctx: &DesignContext) -> Result<Vec<FictitiousTarget>, String> {
        let modes = undamped_modes(ctx.plant);
        let (a, t1) = (
            ctx.limits.max_acceleration,
            ctx.limits.max_velocity / ctx.limits.max_acceleration,
        );
        let mut out = Vec::new();
        for k in self.chosen(modes.omega.len()) {
            if k >= modes.omega.len() {
                return Err(format!(
                    "fictitious mode index {k} is out of range (the plant has {} modes)",
                    modes.omega.len()
                ));
            }
            let p = modes.participation[k];
            for sign in [-1.0, 1.0] {
                let w = modes.omega[k] * (1.0 + sign * self.delta);
                let envelope = 2.0 * p.abs() * a / (w * w);
                let v_ref = envelope * (w * t1 / 2.0).sin().abs().max(REFERENCE_FLOOR);
                out.push(FictitiousTarget {
                    mode: k,
                    omega: w,
                    v_ref,
                    rows: modal_residual_rows(w, p, ctx.tau, ctx.degree),
                });
            }
        }
        Ok(out)
    }
}

impl Objective for Fictitious {
    fn name(&self) -> String {
        let modes = match &self.modes {
            Some(m) => format!("modes {m:?}"),
            None => "all modes".into(),
        };
        let how = if self.v_tol == 0.0 {
            "zero residual rows".to_string()
        } else {
            format!("residual <= {} of the TORB-like reference", self.v_tol)
        };
        format!(
            "fictitious frequencies w(1 +/- {}) for {modes} ({how}), then integral of acceleration squared",
            self.delta
        )
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        ACCELERATION_ENERGY.build(ctx, prog)?;
        let targets = self.targets(ctx)?; // also reports a mode index out of range
        if self.v_tol > 0.0 {
            for t in targets {
                let r = &t.rows / t.v_ref;
                prog.add_norm_row(NormRow {
                    norms: vec![vec![
                        (sparse_row(r.row(0).iter().copied()), 0.0),
                        (sparse_row(r.row(1).iter().copied()), 0.0),
                    ]],
                    linear: Vec::new(),
                    rhs: self.v_tol,
                });
            }
        }
        Ok(())
    }
    fn extra_equalities(&self, ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        if self.v_tol > 0.0 {
            return None;
        }
        let targets = self.targets(ctx).ok()?;
        let mut e = stack_rows(
            &targets.iter().map(|t| t.rows.clone()).collect::<Vec<_>>(),
            ctx.degree + 1,
        );
        for i in 0..e.nrows() {
            let a = e.row(i).amax();
            if a > 0.0 {
                e.row_mut(i).scale_mut(1.0 / a);
            }
        }
        let n = e.nrows();
        Some((e, DVector::zeros(n)))
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        match self.targets(ctx) {
            Ok(ts) => ts
                .iter()
                .map(|t| (&t.rows * DVector::from_column_slice(c)).norm() / t.v_ref)
                .fold(0.0, f64::max),
            Err(_) => f64::NAN,
        }
    }
    fn infeasible_hint(&self, ctx: &DesignContext) -> Option<String> {
        let targets = self.targets(ctx).ok()?;
        let mut modes: Vec<usize> = targets.iter().map(|t| t.mode).collect();
        modes.dedup();
        let omegas: Vec<String> = targets.iter().map(|t| format!("{:.4}", t.omega)).collect();
        let tau = super::fmt_s(ctx.tau);
        Some(if self.v_tol == 0.0 {
            format!(
                "the fictitious-frequency rows (4 per mode, {} rows for modes {modes:?} at w = [{}] rad/s) are infeasible with the exact rows and |ü| ≤ a_max = {} m/s² at tau = {tau} s with {} free coefficients (each mode needs 4); add extra_degrees, fewer modes, or v_tol > 0",
                2 * targets.len(),
                omegas.join(", "),
                ctx.limits.max_acceleration,
                free_coefficients(ctx)
            )
        } else {
            format!(
                "the fictitious-frequency cones (residual ≤ {} of the TORB-like reference at w = [{}] rad/s) are infeasible with the exact rows and |ü| ≤ a_max = {} m/s² at tau = {tau} s",
                self.v_tol,
                omegas.join(", "),
                ctx.limits.max_acceleration
            )
        })
    }
}

// ---------------------------------------------------------------------------------------
// Peak surface elevation.

/// Minimise the peak free-surface elevation at the wall, max_t |δ(t)|, δ = Σ_i q_i (Eq. 14
/// with unit mode functions at x = ±W/2), sampled at t_k = τk/K, K = max(100, 8(m+1)), over the
/// acceleration stage: an LP in (c, r) with ±δ(t_k) ≤ r. Optional `max_surface` (m) also caps
/// |δ(t_k)|. By linearity this bounds the whole linear manoeuvre: the deceleration stage is
/// the negated acceleration profile started from rest, so its response is the mirror image
/// −x(t), and the cruise is at rest when the exact rows hold. The measure is max |δ| on a
/// 4× finer grid (m); [`PeakElevation::sampled_peak`] is the program's own objective.
pub struct PeakElevation {
    pub max_surface: Option<f64>,
}

impl PeakElevation {
    /// Samples of the LP.
    pub fn samples(ctx: &DesignContext) -> usize {
        100.max(8 * (ctx.degree + 1))
    }

    /// Rows of δ(t_k) = Σ_i q_i(t_k), k = 1..=samples (samples × (m+1)).
    pub fn surface_rows(ctx: &DesignContext, samples: usize) -> Result<DMatrix<f64>, String> {
        let out = Self::surface_output(ctx)?;
        Ok(stage_outputs(
            ctx.ss, ctx.tau, samples, ctx.degree, None, &out,
        ))
    }

    /// δ = Σ_i q_i as a row on the state [Θ; Θ̇] (Θ = [φ, q_1..q_n]).
    fn surface_output(ctx: &DesignContext) -> Result<DMatrix<f64>, String> {
        let t = needs_tank(ctx, "peak_elevation")?;
        let ns = ctx.ss.b.len();
        Ok(DMatrix::from_fn(1, ns, |_, i| {
            if (1..=t.params.modes).contains(&i) {
                1.0
            } else {
                0.0
            }
        }))
    }

    /// max_k |δ(t_k)| of one command c over K samples (m): one march of a single input.
    fn peak_of(ctx: &DesignContext, c: &[f64], samples: usize) -> f64 {
        match Self::surface_output(ctx) {
            Ok(out) => {
                let cv = DMatrix::from_column_slice(c.len(), 1, c);
                stage_outputs(ctx.ss, ctx.tau, samples, ctx.degree, Some(&cv), &out).amax()
            }
            Err(_) => f64::NAN,
        }
    }

    /// max_k |δ(t_k)| on the LP's own grid (m).
    pub fn sampled_peak(ctx: &DesignContext, c: &[f64]) -> f64 {
        Self::peak_of(ctx, c, Self::samples(ctx))
    }
}

/// States x(τk/K), k = 1..=K, of the acceleration stage from rest as rows in c (each
/// 2N × (m+1)): [`stage_outputs`] with the identity as output map and as inputs.
pub fn stage_states(ss: &StateSpace, tau: f64, samples: usize, m: usize) -> Vec<DMatrix<f64>> {
    let ns = ss.b.len();
    let all = stage_outputs(ss, tau, samples, m, None, &DMatrix::identity(ns, ns));
    (0..samples)
        .map(|k| all.rows(k * ns, ns).into_owned())
        .collect()
}

/// Outputs O x(τk/K), k = 1..=K (rows (k−1)r..kr of the (K·r) × L result), of the acceleration stage from rest under the
/// commands ü = Σ_j C_jl P̃_j(t/τ), one per column l of `inputs` ((m+1) × L; None: the
/// identity, so the outputs are rows in c), O = `output` (r × 2N).
///
/// One march through the sample times: panels of length H = τ/(K·sub) with ρ̄H ≤ 2 (as in
/// [`rows::response_rows`]), x ← e^{AH} x + H Σ_g w_g e^{AH(1−x_g)} b ü((q + x_g)H), with
/// G = ⌈(m + 1 + d)/2⌉ Gauss nodes, d the smallest degree with (ρ̄H)^d/d! ≤ 1e-17: the
/// polynomial factor is integrated exactly and the exponential's Taylor remainder is below
/// 1e-17 relative. Undamped plants march in modal coordinates (ψ, ψ̇), where e^{AH} is a
/// rotation per mode and the kernel is closed form; others use matrix exponentials. The node
/// sums are matrix products (kernel × basis values).
pub fn stage_outputs(
    ss: &StateSpace,
    tau: f64,
    samples: usize,
    m: usize,
    inputs: Option<&DMatrix<f64>>,
    output: &DMatrix<f64>,
) -> DMatrix<f64> {
    let ns = ss.b.len();
    let r = output.nrows();
    let dt = tau / samples as f64;
    let sub = ((ss.spectral_radius * dt / 2.0).ceil() as usize).max(1);
    let h = dt / sub as f64;
    let rh = ss.spectral_radius * h;
    let mut d = 1usize;
    let mut term = rh;
    while term > 1e-17 && d < 60 {
        d += 1;
        term *= rh / d as f64;
    }
    let nodes = (m + 1 + d).div_ceil(2);
    let (x, w) = basis::gauss_legendre01(nodes);
    // phi = e^{AH}, kernel columns H w_g e^{AH(1−x_g)} b, and the output map, in the
    // marching coordinates.
    let (phi, mut kernel, out) = match &ss.modes {
        Some(md) => {
            let n = md.omega.len();
            let mut phi = DMatrix::zeros(ns, ns);
            for (k, &om) in md.omega.iter().enumerate() {
                let (sn, cs) = (om * h).sin_cos();
                phi[(k, k)] = cs;
                phi[(k, n + k)] = if om > 0.0 { sn / om } else { h };
                phi[(n + k, k)] = -om * sn;
                phi[(n + k, n + k)] = cs;
            }
            let kernel = DMatrix::from_fn(ns, nodes, |i, g| {
                let k = i % n;
                let (om, p) = (md.omega[k], md.participation[k]);
                let t = h * (1.0 - x[g]);
                if i < n {
                    p * if om > 0.0 { (om * t).sin() / om } else { t }
                } else {
                    p * (om * t).cos()
                }
            });
            // x = [Φψ; Φψ̇]
            let mut tmat = DMatrix::zeros(ns, ns);
            tmat.view_mut((0, 0), (n, n)).copy_from(&md.shapes);
            tmat.view_mut((n, n), (n, n)).copy_from(&md.shapes);
            (phi, kernel, output * tmat)
        }
        None => {
            let mut kernel = DMatrix::zeros(ns, nodes);
            for g in 0..nodes {
                kernel.set_column(g, &((&ss.a * (h * (1.0 - x[g]))).exp() * &ss.b));
            }
            ((&ss.a * h).exp(), kernel, output.clone())
        }
    };
    for g in 0..nodes {
        kernel.column_mut(g).scale_mut(w[g] * h);
    }
    let cols = inputs.map_or(m + 1, |c| c.ncols());
    let mut state = DMatrix::zeros(ns, cols);
    let mut next = DMatrix::zeros(ns, cols);
    let mut vals = DMatrix::zeros(nodes, m + 1);
    let mut points = vec![0.0; nodes];
    let mut u = DMatrix::zeros(nodes, cols);
    let mut outs = DMatrix::zeros(samples * r, cols);
    for q in 0..samples * sub {
        for (p, xg) in points.iter_mut().zip(&x) {
            *p = (q as f64 + xg) * h / tau;
        }
        let increment = match inputs {
            // One command: ü at the nodes by Clenshaw.
            Some(c) if cols == 1 => {
                basis::eval_at(c.as_slice(), &points, u.as_mut_slice());
                &u
            }
            Some(c) => {
                basis::values_at(&points, &mut vals);
                u.gemm(1.0, &vals, c, 0.0);
                &u
            }
            None => {
                basis::values_at(&points, &mut vals);
                &vals
            }
        };
        next.gemm(1.0, &phi, &state, 0.0);
        next.gemm(1.0, &kernel, increment, 1.0);
        std::mem::swap(&mut state, &mut next);
        if (q + 1) % sub == 0 {
            let k = q / sub;
            outs.rows_mut(k * r, r).gemm(1.0, &out, &state, 0.0);
        }
    }
    outs
}

impl Objective for PeakElevation {
    fn name(&self) -> String {
        match self.max_surface {
            Some(s) => format!(
                "peak elevation (minimise max |sum q_i(t)|, capped at {s} m) over the manoeuvre"
            ),
            None => "peak elevation (minimise max |sum q_i(t)|) over the manoeuvre".into(),
        }
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        let s = Self::surface_rows(ctx, Self::samples(ctx))?;
        let sigma = s.amax();
        if sigma == 0.0 {
            return Ok(());
        }
        let r = prog.add_variable();
        prog.add_linear(r, 1.0);
        // Every sample's rows are cutting planes: every 8th sample (and the last) starts in
        // the program, the others join when the solution violates them, so the optimum is the
        // optimum over all samples with a fraction of the rows.
        let last = s.nrows() - 1;
        let mut lp: Vec<(Row, bool)> = Vec::with_capacity(4 * s.nrows());
        for k in 0..s.nrows() {
            let initial = k % 8 == 0 || k == last;
            for sign in [1.0, -1.0] {
                let entries = sparse_row(s.row(k).iter().map(|v| sign * v / sigma));
                let mut with_r = entries.clone();
                with_r.push((r, -1.0));
                lp.push(((with_r, 0.0), initial));
                if let Some(cap) = self.max_surface {
                    lp.push(((entries, cap / sigma), initial));
                }
            }
        }
        prog.add_lazy_rows(lp);
        Ok(())
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        Self::peak_of(ctx, c, 4 * Self::samples(ctx))
    }
    fn infeasible_hint(&self, ctx: &DesignContext) -> Option<String> {
        self.max_surface.map(|cap| {
            format!(
                "the peak-elevation cap |sum q_i(t)| ≤ max_surface = {cap} m at {} sample times of the acceleration stage cannot hold together with the exact rows and |ü| ≤ a_max = {} m/s² at tau = {} s; raise max_surface or lengthen tau",
                Self::samples(ctx),
                ctx.limits.max_acceleration,
                super::fmt_s(ctx.tau)
            )
        })
    }
}

// ---------------------------------------------------------------------------------------
// Minimax over a parameter band.

/// Minimise the worst Eq.-25 residual over a band of depths and/or cable lengths: relative
/// factors f ∈ linspace(−depth, depth, points) (likewise g for the cable; a points × points
/// grid when both are given), the tank rebuilt with h(1+f), l(1+g), its acceleration-stage
/// residual rows R_k. SOCP: minimise r subject to one norm row per sample k,
/// Σ_i ‖w_i (x_i, ẋ_i/ω_n,i)‖₂ / V_torb,k ≤ r (w_i, ω_n,i from the perturbed plant; clarabel
/// gets one second-order cone per coordinate), where V_torb,k is the Eq.-25 amplitude that
/// TORB's acceleration stage (a_max for v_f/a_max seconds) leaves on that plant. So r is the
/// worst stage Vib% of TORB over the band, /100; the measure is the same maximum.
pub struct Minimax {
    pub depth: Option<f64>,
    pub cable_length: Option<f64>,
    pub points: usize,
    /// The last sample rows with what they depend on (tank, τ, degree, a_max, v_f): `build`
    /// and `measure` of one design share them.
    cache: Mutex<Option<(SampleKey, Vec<DMatrix<f64>>)>>,
}

type SampleKey = (TankParams, u64, usize, u64, u64);

impl Minimax {
    pub fn new(depth: Option<f64>, cable_length: Option<f64>, points: usize) -> Minimax {
        Minimax {
            depth,
            cable_length,
            points,
            cache: Mutex::new(None),
        }
    }

    /// The sampled (depth, cable) relative factors.
    pub fn factors(&self) -> Vec<(f64, f64)> {
        let lin = |half: Option<f64>| -> Vec<f64> {
            match half {
                None => vec![0.0],
                Some(hw) => {
                    let p = self.points.max(2);
                    (0..p)
                        .map(|k| -hw + 2.0 * hw * k as f64 / (p - 1) as f64)
                        .collect()
                }
            }
        };
        let (d, l) = (lin(self.depth), lin(self.cable_length));
        d.iter()
            .flat_map(|&f| l.iter().map(move |&g| (f, g)))
            .collect()
    }

    /// Eq.-25-weighted residual rows of each sample divided by its V_torb (2N × (m+1) each).
    pub fn sample_rows(&self, ctx: &DesignContext) -> Result<Vec<DMatrix<f64>>, String> {
        let t = needs_tank(ctx, "minimax")?;
        let key: SampleKey = (
            t.params.clone(),
            ctx.tau.to_bits(),
            ctx.degree,
            ctx.limits.max_acceleration.to_bits(),
            ctx.limits.max_velocity.to_bits(),
        );
        let mut cache = self.cache.lock().unwrap_or_else(|e| e.into_inner());
        if let Some((k, rows)) = cache.as_ref()
            && *k == key
        {
            return Ok(rows.clone());
        }
        let rows = self.compute_sample_rows(t, ctx);
        *cache = Some((key, rows.clone()));
        Ok(rows)
    }

    fn compute_sample_rows(&self, t: &TankPlant, ctx: &DesignContext) -> Vec<DMatrix<f64>> {
        self.factors()
            .into_iter()
            .map(|(f, g)| {
                let plant = perturbed_tank(t, f, g);
                let ss = plant.linear().state_space();
                let (w, om) = (plant.vib_weights(), plant.vib_frequencies());
                let wr = eq25_weighted(&rows::residual_rows(&ss, ctx.tau, ctx.degree), &w, &om);
                let torb = eq25_weighted(
                    &DMatrix::from_column_slice(
                        2 * w.len(),
                        1,
                        torb_stage_state(&ss, ctx).as_slice(),
                    ),
                    &w,
                    &om,
                );
                wr / eq25_amplitude(torb.as_slice())
            })
            .collect()
    }
}

impl Objective for Minimax {
    fn name(&self) -> String {
        let mut band = Vec::new();
        if let Some(d) = self.depth {
            band.push(format!("depth +/-{}%", 100.0 * d));
        }
        if let Some(l) = self.cable_length {
            band.push(format!("cable length +/-{}%", 100.0 * l));
        }
        format!(
            "minimax (worst Eq.-25 stage residual relative to TORB over {}, {} points per parameter)",
            band.join(" x "),
            self.points
        )
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        let samples = self.sample_rows(ctx)?;
        let r = prog.add_variable();
        prog.add_linear(r, 1.0);
        for s in &samples {
            let n = s.nrows() / 2;
            prog.add_norm_row(NormRow {
                norms: (0..n)
                    .map(|i| {
                        vec![
                            (sparse_row(s.row(i).iter().copied()), 0.0),
                            (sparse_row(s.row(n + i).iter().copied()), 0.0),
                        ]
                    })
                    .collect(),
                linear: vec![(r, -1.0)],
                rhs: 0.0,
            });
        }
        Ok(())
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        match self.sample_rows(ctx) {
            Ok(samples) => samples
                .iter()
                .map(|s| {
                    let v: Vec<f64> = (0..s.nrows())
                        .map(|i| dot(s.row(i).iter().copied(), c))
                        .collect();
                    eq25_amplitude(&v)
                })
                .fold(0.0, f64::max),
            Err(_) => f64::NAN,
        }
    }
}

/// The objective a design spec asks for; none means ∫ü² (only used when there are free degrees).
pub fn objective_from_spec(spec: Option<&ObjectiveSpec>) -> Box<dyn Objective> {
    match spec {
        None => Box::new(Energy { jerk: false }),
        Some(ObjectiveSpec::Energy { measure }) => Box::new(Energy {
            jerk: measure.as_deref() == Some("jerk"),
        }),
        Some(ObjectiveSpec::Derivative {
            parameters,
            as_rows,
        }) => Box::new(Derivative {
            parameters: parameters
                .clone()
                .unwrap_or_else(|| vec!["frequencies".to_string()]),
            as_rows: *as_rows,
        }),
        Some(ObjectiveSpec::Fictitious {
            delta,
            modes,
            v_tol,
        }) => Box::new(Fictitious {
            delta: *delta,
            modes: modes.clone(),
            v_tol: *v_tol,
        }),
        Some(ObjectiveSpec::PeakElevation { max_surface }) => Box::new(PeakElevation {
            max_surface: *max_surface,
        }),
        Some(ObjectiveSpec::Minimax {
            depth,
            cable_length,
            points,
        }) => Box::new(Minimax::new(*depth, *cable_length, *points)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{LinearModel, TankParams};

    fn modal_plant(freqs: &[f64], p: &[f64]) -> Plant {
        let n = freqs.len();
        Plant::Modal {
            frequencies: freqs.to_vec(),
            linear: LinearModel {
                m: DMatrix::identity(n, n),
                c: DMatrix::zeros(n, n),
                k: DMatrix::from_fn(n, n, |i, j| if i == j { freqs[i] * freqs[i] } else { 0.0 }),
                b: DVector::from_column_slice(p),
            },
        }
    }

    fn paper_tank(modes: usize) -> TankPlant {
        TankPlant::new(TankParams::paper(modes))
    }

    /// The analytic ω ∂x/∂ω rows against central differences of the residual rows of the modal
    /// plant rebuilt with ω_k(1 ± ε).
    #[test]
    fn frequency_derivative_rows_match_finite_differences() {
        let (freqs, p) = ([2.3, 7.1, 19.0, 33.5], [0.8, -1.3, 0.4, 2.0]);
        let (tau, m) = (1.7, 18);
        let plant = modal_plant(&freqs, &p);
        let analytic = frequency_derivative_rows(&plant, tau, m);
        let eps = 1e-5;
        for k in 0..freqs.len() {
            let at = |f: f64| {
                let mut w = freqs;
                w[k] *= 1.0 + f;
                rows::residual_rows(&modal_plant(&w, &p).linear().state_space(), tau, m)
            };
            let fd = (at(eps) - at(-eps)) / (2.0 * eps);
            let err = (&fd - &analytic[k]).amax() / analytic[k].amax();
            println!("mode {k}: analytic vs central difference, relative {err:.2e}");
            assert!(err < 1e-6, "mode {k}: relative error {err:.3e}");
            // Only mode k's own rows move.
            let n = freqs.len();
            for i in (0..n).filter(|&i| i != k) {
                assert_eq!(analytic[k].row(i).amax(), 0.0);
                assert_eq!(analytic[k].row(n + i).amax(), 0.0);
            }
        }
    }

    /// The undamped modes reconstruct the tank's residual rows: x = Σ_k [Φ_k ψ_k; Φ_k ψ̇_k].
    #[test]
    fn modal_residuals_rebuild_the_tank_residual() {
        let plant = Plant::Tank(paper_tank(5));
        let (tau, m) = (1.6, 24);
        let modes = undamped_modes(&plant);
        let n = modes.omega.len();
        let mut x = DMatrix::zeros(2 * n, m + 1);
        for k in 0..n {
            let r = modal_residual_rows(modes.omega[k], modes.participation[k], tau, m);
            for i in 0..n {
                let phi = modes.shapes[(i, k)];
                for j in 0..=m {
                    x[(i, j)] += phi * r[(0, j)];
                    x[(n + i, j)] += phi * r[(1, j)] * modes.omega[k];
                }
            }
        }
        let direct = rows::residual_rows(&plant.linear().state_space(), tau, m);
        let err = (&x - &direct).amax() / direct.amax();
        println!("modal rebuild of the tank residual: relative {err:.2e}");
        assert!(err < 1e-11, "relative error {err:.3e}");
        let vf = plant.vib_frequencies();
        for k in 0..n {
            assert!((modes.omega[k] - vf[k]).abs() < 1e-10 * vf[k]);
        }
    }

    /// One march through the sample times equals separate response_rows integrations, on the
    /// modal path (undamped) and the matrix-exponential path (damped), at the LP's own sample
    /// count and at a coarse one (several panels per sample); a single-command march equals
    /// the rows applied to it.
    #[test]
    fn stage_states_match_response_rows() {
        for damping in [0.0, 0.05] {
            let mut params = TankParams::paper(5);
            params.damping_ratio = damping;
            let plant = Plant::Tank(TankPlant::new(params));
            let ss = plant.linear().state_space();
            assert_eq!(ss.modes.is_some(), damping == 0.0);
            for (tau, m, k) in [(1.6, 24, 37), (1.6, 24, 200), (2.3, 40, 7)] {
                let states = stage_states(&ss, tau, k, m);
                for s in [0, k / 7, k / 2, k - 1] {
                    let t = tau * (s + 1) as f64 / k as f64;
                    let direct = rows::response_rows(&ss, tau, t, m);
                    let err = (&states[s] - &direct).amax() / direct.amax();
                    println!(
                        "damping {damping}, m = {m}, K = {k}, sample {s}: marched vs response_rows, relative {err:.2e}"
                    );
                    assert!(err < 1e-12, "sample {s}: relative error {err:.3e}");
                }
                let c: Vec<f64> = (0..=m)
                    .map(|j| ((j * 7 % 5) as f64 - 2.0) / (1.0 + j as f64))
                    .collect();
                let cv = DMatrix::from_column_slice(m + 1, 1, &c);
                let out = DMatrix::identity(ss.b.len(), ss.b.len());
                let one = stage_outputs(&ss, tau, k, m, Some(&cv), &out);
                let ns = ss.b.len();
                for s in 0..k {
                    let want = &states[s] * &cv;
                    let err = (one.rows(s * ns, ns) - &want).amax() / want.amax().max(1e-300);
                    assert!(err < 1e-12, "single input, sample {s}: relative {err:.3e}");
                }
            }
        }
    }

    /// On the exact rows the depth sensitivity is a combination of the frequency sensitivities
    /// (the nominal residual vanishes), so minimising over frequencies bounds it too.
    #[test]
    fn depth_derivative_lies_in_the_frequency_span_on_the_exact_rows() {
        let t = paper_tank(2);
        let plant = Plant::Tank(t.clone());
        let ss = plant.linear().state_space();
        // N = 3: 11 minimal coefficients, 8 free ones > 2N = 6 frequency conditions.
        let (tau, m) = (1.6, 18);
        let ex = rows::exact_rows(&ss, tau, crate::problem::Smoothness::Smooth, m, 0.3);
        let (_, z) = program::eliminate(&ex.matrix, &ex.rhs, 1e-9).unwrap();
        let freq = stack_rows(&frequency_derivative_rows(&plant, tau, m), m + 1) * &z;
        let depth = parameter_derivative_rows(&t, TankParameter::Depth, tau, m) * &z;
        // Each depth row (restricted to the null space) as a combination of frequency rows.
        let ft = freq.transpose();
        let fit = ft
            .clone()
            .svd(true, true)
            .solve(&depth.transpose(), 1e-12)
            .unwrap();
        let err = (&ft * fit - depth.transpose()).amax() / depth.amax();
        println!("depth rows outside the frequency span: relative {err:.2e}");
        assert!(err < 1e-6, "relative misfit {err:.3e}");
    }
}
