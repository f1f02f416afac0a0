//! Peak-elevation objective: the smallest peak free-surface elevation at the wall over the
//! acceleration stage, an LP on sample times with cutting planes; and the stage march that
//! samples the response.

use super::{DesignContext, Program, Staged, needs_tank, sparse_row};
use crate::command::basis;
use crate::design::program::Row;
use crate::design::rows;
use crate::plant::StateSpace;
use nalgebra::DMatrix;

/// Minimise the peak free-surface elevation at the wall, max_t |δ(t)|, δ = Σ_i q_i (Eq. 14
/// with unit mode functions at x = ±W/2), sampled at t_k = τk/K, K = max(100, 8(m+1)), over the
/// acceleration stage: an LP in (c, r) with ±δ(t_k) ≤ r. Optional `max_surface` (m) also caps
/// |δ(t_k)|. By linearity this bounds the whole linear manoeuvre: the deceleration stage is
/// the negated acceleration profile started from rest, so its response is the mirror image
/// −x(t), and the cruise is at rest when the exact rows hold. The measure is max |δ| on a
/// 4× finer grid (m); [`PeakElevation::sampled_peak`] is the program's own objective.
///
/// Cost: K = max(100, 8(m+1)) samples, one march of K·sub panels (sub = ⌈ρ̄τ/(2K)⌉), each
/// O(N(N + G)(m+1)) with G ≈ (m + 1 + d)/2 nodes; an LP with 2K lazy rows (4K with
/// `max_surface`), an eighth of them in the first solve; the measure is one single-command
/// march over 4K samples.
pub struct PeakElevation {
    /// Upper bound on |Σ q_i| (m) as a constraint, besides the minimised peak.
    pub max_surface: Option<f64>,
}

impl PeakElevation {
    /// Samples of the LP.
    pub fn samples(ctx: &DesignContext) -> usize {
        100.max(8 * (ctx.degree + 1))
    }

    /// The outputs O x(τk/K) of the stage as rows in c ((K·r) × (m+1)): [`stage_outputs`] on a
    /// time-invariant plant, the LTV states of the stage's own stretch of l(t) on a hoisting
    /// one ([`crate::design::ltv_rows::sampled_rows`]).
    fn rows_of(ctx: &DesignContext, out: &DMatrix<f64>, samples: usize) -> DMatrix<f64> {
        let Some(h) = ctx.hoisted(ctx.plant) else {
            return stage_outputs(ctx.ss, ctx.tau, samples, ctx.degree, None, out);
        };
        let t0 = ctx.stage_start();
        let states = crate::design::ltv_rows::sampled_rows(&h, (t0, t0 + ctx.tau), ctx.degree, samples);
        let r = out.nrows();
        let mut rows = DMatrix::zeros(samples * r, ctx.degree + 1);
        for (k, x) in states.iter().enumerate() {
            rows.view_mut((k * r, 0), (r, ctx.degree + 1)).copy_from(&(out * x));
        }
        rows
    }

    /// δ = Σ_i q_i as a row on the state [Θ; Θ̇] (Θ = [φ, q_1..q_n]).
    fn surface_output(ctx: &DesignContext) -> Result<DMatrix<f64>, String> {
        let modes = needs_tank(ctx.plant.sloshing_modes(), "peak_elevation")?;
        let ns = ctx.ss.b.len();
        Ok(DMatrix::from_fn(1, ns, |_, i| {
            if (1..=modes).contains(&i) { 1.0 } else { 0.0 }
        }))
    }

    /// max_k |δ(t_k)| of one command c over K samples (m): one march of a single input.
    fn peak_on(ctx: &DesignContext, out: &DMatrix<f64>, c: &[f64], samples: usize) -> f64 {
        let cv = DMatrix::from_column_slice(c.len(), 1, c);
        if ctx.hoist_aware() {
            return (Self::rows_of(ctx, out, samples) * cv).amax();
        }
        stage_outputs(ctx.ss, ctx.tau, samples, ctx.degree, Some(&cv), out).amax()
    }

    /// max_k |δ(t_k)| on the LP's own grid (m).
    pub fn sampled_peak(ctx: &DesignContext, c: &[f64]) -> f64 {
        match Self::surface_output(ctx) {
            Ok(out) => Self::peak_on(ctx, &out, c, Self::samples(ctx)),
            Err(_) => f64::NAN,
        }
    }
}

impl Staged for PeakElevation {
    /// The surface output row δ = Σ_i q_i on the state.
    type Data = DMatrix<f64>;
    fn name(&self) -> String {
        match self.max_surface {
            Some(s) => format!(
                "peak elevation (minimise max |sum q_i(t)|, capped at {s} m) over the manoeuvre"
            ),
            None => "peak elevation (minimise max |sum q_i(t)|) over the manoeuvre".into(),
        }
    }
    fn prepare(&self, ctx: &DesignContext) -> Result<DMatrix<f64>, String> {
        Self::surface_output(ctx)
    }
    fn build_with(
        &self,
        ctx: &DesignContext,
        out: &DMatrix<f64>,
        prog: &mut Program,
    ) -> Result<(), String> {
        let s = Self::rows_of(ctx, out, Self::samples(ctx));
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
    fn measure_with(&self, ctx: &DesignContext, out: &DMatrix<f64>, c: &[f64]) -> f64 {
        Self::peak_on(ctx, out, c, 4 * Self::samples(ctx))
    }
    fn infeasible_hint_with(
        &self,
        ctx: &DesignContext,
        _out: Option<&DMatrix<f64>>,
    ) -> Option<String> {
        self.max_surface.map(|cap| {
            format!(
                "the peak-elevation cap |sum q_i(t)| ≤ max_surface = {cap} m at {} sample times of the acceleration stage cannot hold together with the exact rows and |ü| ≤ a_max = {} m/s² at tau = {} s; raise max_surface or lengthen tau",
                Self::samples(ctx),
                ctx.limits.max_acceleration,
                crate::design::fmt_s(ctx.tau)
            )
        })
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
/// One march through the sample times: panels of length H = τ/(K·sub) with ρ̄H ≤ 2
/// (`rows::panel_count`, as in `rows::response_rows`), x ← e^{AH} x + H Σ_g w_g
/// e^{AH(1−x_g)} b ü((q + x_g)H), with G = ⌈(m + 1 + d)/2⌉ Gauss nodes, d the smallest degree
/// with (ρ̄H)^d/d! ≤ 1e-17: the polynomial factor is integrated exactly and the exponential's
/// Taylor remainder is below 1e-17 relative. Undamped plants march in modal coordinates
/// (ψ, ψ̇), where e^{AH} is a rotation per mode and the kernel is closed form; others use the
/// matrix exponentials of `rows::panel_kernel`. The node sums are matrix products (kernel ×
/// basis values). `response_rows` itself is not called per sample: it integrates each sample
/// from rest with its own panels and nodes, K times the work of one march and different
/// rounding.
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
    let sub = rows::panel_count(ss, dt);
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
            let (phi, kernel) = rows::panel_kernel(ss, h, &x);
            (phi, kernel, output.clone())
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{Plant, TankParams, TankPlant};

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
}
