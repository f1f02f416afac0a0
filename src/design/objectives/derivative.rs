//! Derivative objective: the residual's sensitivity to the natural frequencies, the depth or
//! the cable length, minimised as a norm or held at zero as equality rows.

use super::energy::ACCELERATION_ENERGY;
use super::{
    DesignContext, Program, Staged, add_gram, eq25_weighted, free_coefficients, needs_tank,
    stack_rows, undamped_modes,
};
use crate::design::{program, rows};
use crate::plant::{Parameter, Plant};
use nalgebra::{DMatrix, DVector};

/// ω_k ∂x(τ)/∂ω_k of the acceleration-stage residual state x = [Θ; Θ̇] for every undamped
/// mode k (mode shapes and participations held fixed), unweighted, 2N × (m+1) each. With
/// Θ = Φψ the block is [Φ_k ω∂ψ_k/∂ω; Φ_k ω∂ψ̇_k/∂ω] where ω∂ψ/∂ω = p(Im I' − Im I/ω) and
/// ω∂ψ̇/∂ω = p ω Re I' ([`super::mode_integrals`]): dimensionless per relative frequency change.
pub fn frequency_derivative_rows(plant: &Plant, tau: f64, m: usize) -> Vec<DMatrix<f64>> {
    let modes = undamped_modes(plant);
    let n = modes.omega.len();
    (0..n)
        .map(|k| {
            let (w, p) = (modes.omega[k], modes.participation[k]);
            let (i0, i1) = rows::mode_integrals(w, tau, m);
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
/// Relative FD step of the depth / cable-length sensitivities.
const FD_STEP: f64 = 1e-5;

/// p ∂x/∂p (p = depth or cable length, so per relative change) of the stage residual state
/// of the context's plant, which carries `parameter` ([`Plant::has_parameter`]): central
/// difference with relative step 1e-5 of the stage rows of the rebuilt plants
/// ([`DesignContext::stage_rows_of`]: on a hoisting plant each flies its own, scaled l(t)),
/// unweighted (2N × (m+1)).
pub fn parameter_derivative_rows(ctx: &DesignContext, parameter: Parameter) -> DMatrix<f64> {
    let at = |f: f64| {
        let plant = ctx.plant.perturbed(parameter, f);
        ctx.stage_rows_of(&plant, ctx.tau, ctx.degree)
    };
    (at(FD_STEP) - at(-FD_STEP)) / (2.0 * FD_STEP)
}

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
///
/// Cost: one N × N eigenproblem and O(N²(m+1)) closed-form entries for the frequencies, two
/// perturbed tanks (eigenproblem and residual rows) per depth / cable parameter; W D has
/// 2N(N + p) rows (p tank parameters), its Gram O(N(N + p)(m+1)²); one QP in the free
/// coefficients; with `as_rows` one more SVD of W D Z. Prepared once per design (τ).
pub struct Derivative {
    /// The parameters: `frequencies`, `depth`, `cable_length`.
    pub parameters: Vec<String>,
    /// Zero derivatives as equality rows instead of minimising them.
    pub as_rows: bool,
}

/// What a derivative objective derives from the context: W D, and with `as_rows` its
/// independent conditions (None where the exact rows cannot be eliminated).
pub(crate) struct DerivativeData {
    /// W D: the weighted blocks stacked.
    rows: DMatrix<f64>,
    conditions: Option<DerivativeConditions>,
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
    pub(crate) fn weighted_blocks(&self, ctx: &DesignContext) -> Result<Vec<DMatrix<f64>>, String> {
        let (weights, freqs) = (ctx.plant.vib_weights(), ctx.plant.vib_frequencies());
        let mut blocks = Vec::new();
        for p in &self.parameters {
            match p.as_str() {
                "frequencies" if ctx.hoist_aware() => {
                    return Err("derivative parameter `frequencies` is not defined on a hoist-aware design (a hoisting plant's frequencies change during the move): use `cable_length`".into());
                }
                "frequencies" => {
                    blocks.extend(frequency_derivative_rows(ctx.plant, ctx.tau, ctx.degree))
                }
                "depth" | "cable_length" => {
                    let which = if p == "depth" {
                        Parameter::Depth
                    } else {
                        Parameter::CableLength
                    };
                    needs_tank(ctx.plant.has_parameter(which).then_some(()), "derivative")?;
                    blocks.push(parameter_derivative_rows(ctx, which));
                }
                other => return Err(format!("unknown derivative parameter `{other}`")),
            }
        }
        Ok(blocks
            .iter()
            .map(|b| eq25_weighted(b, &weights, &freqs))
            .collect())
    }

    fn conditions(
        &self,
        ctx: &DesignContext,
        weighted: &[DMatrix<f64>],
    ) -> Option<DerivativeConditions> {
        // W D c = 0 is homogeneous: blocks scaled to unit max keep its solution set and stop
        // the small blocks of the higher modes from passing for rank deficiency in the SVD
        // below (per block, not per row, so that finite-difference noise is not amplified).
        let blocks: Vec<DMatrix<f64>> = weighted
            .iter()
            .map(|b| {
                let a = b.amax();
                if a > 0.0 { b / a } else { b.clone() }
            })
            .collect();
        let d = stack_rows(&blocks, ctx.degree + 1);
        let ex = ctx.exact_rows();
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

impl Staged for Derivative {
    type Data = DerivativeData;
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
    /// Also reports a parameter this plant lacks.
    fn prepare(&self, ctx: &DesignContext) -> Result<DerivativeData, String> {
        let blocks = self.weighted_blocks(ctx)?;
        Ok(DerivativeData {
            rows: stack_rows(&blocks, ctx.degree + 1),
            conditions: self
                .as_rows
                .then(|| self.conditions(ctx, &blocks))
                .flatten(),
        })
    }
    fn build_with(
        &self,
        ctx: &DesignContext,
        data: &DerivativeData,
        prog: &mut Program,
    ) -> Result<(), String> {
        if self.as_rows {
            ACCELERATION_ENERGY.add_to(ctx, prog);
        } else {
            add_gram(prog, &(data.rows.transpose() * &data.rows));
        }
        Ok(())
    }
    fn extra_equalities_with(
        &self,
        _ctx: &DesignContext,
        data: &DerivativeData,
    ) -> Option<(DMatrix<f64>, DVector<f64>)> {
        let c = data.conditions.as_ref()?;
        let n = c.rows.nrows();
        (n > 0).then(|| (c.rows.clone(), DVector::zeros(n)))
    }
    fn measure_with(&self, _ctx: &DesignContext, data: &DerivativeData, c: &[f64]) -> f64 {
        (&data.rows * DVector::from_column_slice(c)).norm()
    }
    fn infeasible_hint_with(
        &self,
        ctx: &DesignContext,
        data: Option<&DerivativeData>,
    ) -> Option<String> {
        if !self.as_rows {
            return None;
        }
        let what = self.parameters.join(", ");
        let a_max = ctx.limits.max_acceleration;
        let tau = crate::design::fmt_s(ctx.tau);
        Some(match data.and_then(|d| d.conditions.as_ref()) {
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

#[cfg(test)]
mod tests {
    use super::super::tests::{modal_plant, paper_tank};
    use super::*;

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

    /// On the exact rows the depth sensitivity is a combination of the frequency sensitivities
    /// (the nominal residual vanishes), so minimising over frequencies bounds it too.
    #[test]
    fn depth_derivative_lies_in_the_frequency_span_on_the_exact_rows() {
        let t = paper_tank(2);
        let plant = Plant::from(t);
        let ss = plant.linear().state_space();
        // N = 3: 11 minimal coefficients, 8 free ones > 2N = 6 frequency conditions.
        let (tau, m) = (1.6, 18);
        let ex = rows::exact_rows(&ss, tau, crate::problem::Smoothness::Smooth, m, 0.3);
        let (_, z) = program::eliminate(&ex.matrix, &ex.rhs, 1e-9).unwrap();
        let freq = stack_rows(&frequency_derivative_rows(&plant, tau, m), m + 1) * &z;
        let limits = crate::problem::Limits::paper();
        let ctx = DesignContext {
            plant: &plant,
            ss: &ss,
            tau,
            degree: m,
            smoothness: crate::problem::Smoothness::Smooth,
            limits: &limits,
            stage: crate::design::Stage::Acceleration,
        };
        let depth = parameter_derivative_rows(&ctx, Parameter::Depth) * &z;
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
