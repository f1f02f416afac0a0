//! Fictitious-frequency objective: zero or bounded single-mode residuals at ω_k(1 ± Δ) next
//! to the chosen modes, then ∫ü².

use super::energy::ACCELERATION_ENERGY;
use super::{
    DesignContext, Program, Staged, free_coefficients, mode_integrals, sparse_row, stack_rows,
    undamped_modes,
};
use crate::design::program::NormRow;
use nalgebra::{DMatrix, DVector};

/// Rows (ψ(τ), ψ̇(τ)/ω) (2 × (m+1)) of one undamped mode ψ̈ + ω²ψ = p ü after the
/// acceleration stage; its norm is the mode's residual amplitude.
pub fn modal_residual_rows(omega: f64, p: f64, tau: f64, m: usize) -> DMatrix<f64> {
    let (i0, _) = mode_integrals(omega, tau, m);
    DMatrix::from_fn(2, m + 1, |r, j| {
        p / omega * if r == 0 { i0[j].im } else { i0[j].re }
    })
}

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
///
/// Cost: 2 targets per chosen mode, each 2 × (m+1) closed-form rows (one Bessel recurrence of
/// length m + ωτ/2 + 40) after one N × N eigenproblem; the program gains 2·modes cones of
/// dimension 3 (v_tol > 0) or 4·modes equality rows (v_tol = 0).
pub struct Fictitious {
    /// Relative spread ±δ of the fictitious frequencies around each mode.
    pub delta: f64,
    /// The modes (1-based) that get targets; None: every mode.
    pub modes: Option<Vec<usize>>,
    /// Residual allowed at each target, relative to TORB's (0: equality rows).
    pub v_tol: f64,
}

/// Floor of V_ref relative to its envelope (see [`Fictitious`]).
const REFERENCE_FLOOR: f64 = 0.1;

/// One fictitious frequency: its rows and reference amplitude.
pub(crate) struct FictitiousTarget {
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
}

impl Staged for Fictitious {
    type Data = Vec<FictitiousTarget>;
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
    /// The targets; an error names a mode index out of range.
    fn prepare(&self, ctx: &DesignContext) -> Result<Vec<FictitiousTarget>, String> {
        if ctx.hoist_aware() {
            return Err("objective `fictitious` is not defined on a hoist-aware design: its targets ω_i(1 ± Δ) belong to a time-invariant plant".into());
        }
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
    fn build_with(
        &self,
        ctx: &DesignContext,
        targets: &Vec<FictitiousTarget>,
        prog: &mut Program,
    ) -> Result<(), String> {
        ACCELERATION_ENERGY.add_to(ctx, prog);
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
    fn extra_equalities_with(
        &self,
        ctx: &DesignContext,
        targets: &Vec<FictitiousTarget>,
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        if self.v_tol > 0.0 {
            return None;
        }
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
    fn measure_with(&self, _ctx: &DesignContext, ts: &Vec<FictitiousTarget>, c: &[f64]) -> f64 {
        ts.iter()
            .map(|t| (&t.rows * DVector::from_column_slice(c)).norm() / t.v_ref)
            .fold(0.0, f64::max)
    }
    fn infeasible_hint_with(
        &self,
        ctx: &DesignContext,
        targets: Option<&Vec<FictitiousTarget>>,
    ) -> Option<String> {
        let targets = targets?;
        let mut modes: Vec<usize> = targets.iter().map(|t| t.mode).collect();
        modes.dedup();
        let omegas: Vec<String> = targets.iter().map(|t| format!("{:.4}", t.omega)).collect();
        let tau = crate::design::fmt_s(ctx.tau);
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

#[cfg(test)]
mod tests {
    use super::super::tests::paper_tank;
    use super::*;
    use crate::design::rows;
    use crate::plant::Plant;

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
}
