//! Exact PSC constraints as linear rows in the Legendre coefficients c of ü(s) = Σ c_j P̃_j(s).

use crate::command::basis;
use crate::plant::{StateSpace, UndampedModes};
use crate::problem::Smoothness;
use nalgebra::Complex;
use nalgebra::{DMatrix, DVector};

/// Residual state after the acceleration stage, x(τ) = ∫₀^τ e^{A(τ−t)} b ü(t) dt = R(τ) c:
/// the state-space form of the paper's Eq. 10–12, valid for any damping (non-proportional,
/// over- or critically damped alike). Column j is the response to P̃_j(t/τ).
///
/// Undamped plants (C = 0) use the closed form through their modes (`modal_rows`); every
/// other plant the quadrature of `response_rows`. Tests hold the two to 1e-13.
pub fn residual_rows(ss: &StateSpace, tau: f64, m: usize) -> DMatrix<f64> {
    match &ss.modes {
        Some(modes) => modal_rows(modes, tau, m),
        None => response_rows(ss, tau, tau, m),
    }
}

/// Closed-form residual rows of an undamped plant: with Θ = Φψ each mode obeys
/// ψ̈_k + ω_k²ψ_k = p_k ü, and ψ̇_k(τ) + iω_kψ_k(τ) = p_k Σ_j c_j I_j(ω_k) ([`mode_integrals`]).
pub(crate) fn modal_rows(modes: &UndampedModes, tau: f64, m: usize) -> DMatrix<f64> {
    let n = modes.omega.len();
    let mut psi = DMatrix::zeros(n, m + 1);
    let mut dpsi = DMatrix::zeros(n, m + 1);
    for k in 0..n {
        let (w, p) = (modes.omega[k], modes.participation[k]);
        let (i0, _) = mode_integrals(w, tau, m);
        for j in 0..=m {
            psi[(k, j)] = p * i0[j].im / w;
            dpsi[(k, j)] = p * i0[j].re;
        }
    }
    let mut r = DMatrix::zeros(2 * n, m + 1);
    r.view_mut((0, 0), (n, m + 1))
        .copy_from(&(&modes.shapes * psi));
    r.view_mut((n, 0), (n, m + 1))
        .copy_from(&(&modes.shapes * dpsi));
    r
}

/// I_j = ∫₀^τ e^{iω(τ−t)} P̃_j(t/τ) dt and I'_j = ∂I_j/∂ω, j = 0..=m, in closed form:
/// with z = ωτ/2, ∫₋₁¹ e^{−izx} P_j(x) dx = 2(−i)^j j_j(z) gives I_j = τ e^{iz} (−i)^j j_j(z) and
/// I'_j = (τ²/2) e^{iz} (−i)^j (i j_j(z) + j_j'(z)), j_j' = j_{j−1} − (j+1) j_j / z
/// (spherical Bessel functions, `spherical_bessel`). For ψ̈ + ω²ψ = p ü from rest,
/// ψ̇(τ) + iωψ(τ) = p Σ_j c_j I_j.
pub fn mode_integrals(omega: f64, tau: f64, m: usize) -> (Vec<Complex<f64>>, Vec<Complex<f64>>) {
    let z = omega * tau / 2.0;
    let jn = spherical_bessel(m + 1, z);
    let e = Complex::new(z.cos(), z.sin());
    let mut i0 = Vec::with_capacity(m + 1);
    let mut i1 = Vec::with_capacity(m + 1);
    let mut phase = e; // e^{iz} (−i)^j
    for j in 0..=m {
        let dj = if j == 0 {
            -jn[1]
        } else if z > 0.0 {
            jn[j - 1] - (j as f64 + 1.0) * jn[j] / z
        } else {
            // z → 0: j_j'(0) = 1/3 for j = 1, 0 otherwise
            if j == 1 { 1.0 / 3.0 } else { 0.0 }
        };
        i0.push(phase * (tau * jn[j]));
        i1.push(phase * Complex::new(dj, jn[j]) * (tau * tau / 2.0));
        phase *= Complex::new(0.0, -1.0);
    }
    (i0, i1)
}

/// Spherical Bessel functions j_0(z)..j_m(z), z ≥ 0: Miller's backward recurrence
/// j_{n−1} = (2n+1)/z j_n − j_{n+1} from well above max(m, z), normalised with the identity
/// Σ (2n+1) j_n² = 1 (which never vanishes, unlike j_0 = sin z / z at z = kπ), its sign fixed
/// by the larger of the directly computed j_0 and j_1.
pub(crate) fn spherical_bessel(m: usize, z: f64) -> Vec<f64> {
    if z < 1e-8 {
        let mut v = vec![0.0; m + 1];
        v[0] = 1.0 - z * z / 6.0;
        if m >= 1 {
            v[1] = z / 3.0;
        }
        return v;
    }
    let start = m + z.ceil() as usize + 40;
    let mut v = vec![0.0; start + 2];
    v[start] = 1e-100;
    for n in (1..=start).rev() {
        v[n - 1] = (2.0 * n as f64 + 1.0) / z * v[n] - v[n + 1];
        if v[n - 1].abs() > 1e100 {
            for x in v[n - 1..].iter_mut() {
                *x *= 1e-100;
            }
        }
    }
    let norm = v
        .iter()
        .enumerate()
        .map(|(n, x)| (2.0 * n as f64 + 1.0) * x * x)
        .sum::<f64>()
        .sqrt();
    let j0 = z.sin() / z;
    let j1 = z.sin() / (z * z) - z.cos() / z;
    let sign = if j0.abs() >= j1.abs() {
        j0.signum() * v[0].signum()
    } else {
        j1.signum() * v[1].signum()
    };
    v.truncate(m + 1);
    v.iter().map(|x| sign * x / norm).collect()
}

/// State at time t_end ≤ τ of the acceleration stage from rest, x(t_end) = ∫₀^{t_end}
/// e^{A(t_end−t)} b ü(t) dt, as rows in the coefficients c (column j: response to P̃_j(t/τ)).
///
/// The integrand is entire, so composite Gauss–Legendre quadrature converges geometrically:
/// panels of length H with ρ̄·H ≤ 2 (ρ̄ ≥ max |λ(A)|, see `StateSpace::spectral_radius`) and ⌈(m+1)/2⌉ + 14 nodes each make the truncation error
/// of the exponential factor below 3e-17 relative, while the polynomial factor is integrated
/// exactly. Kernel values come from G matrix exponentials e^{A H (1 − x_g)} b and powers of
/// e^{A H}, so no eigen-decomposition (and no diagonalisability) is needed.
pub(crate) fn response_rows(ss: &StateSpace, tau: f64, t_end: f64, m: usize) -> DMatrix<f64> {
    let ns = ss.b.len();
    let mut r = DMatrix::zeros(ns, m + 1);
    if t_end <= 0.0 {
        return r;
    }
    let panels = panel_count(ss, t_end);
    let nodes = (m + 1).div_ceil(2) + 14;
    let h = t_end / panels as f64;
    let (x, w) = basis::gauss_legendre01(nodes);
    let (phi, mut kernel) = panel_kernel(ss, h, &x);
    let mut vals = vec![0.0; m + 1];
    for p in (0..panels).rev() {
        // kernel holds e^{A(t_end − t)} b at the nodes t = (p + x_g) H of panel p.
        for g in 0..nodes {
            basis::values_into((p as f64 + x[g]) * h / tau, &mut vals);
            let wg = w[g] * h;
            let col = kernel.column(g);
            for (j, &pj) in vals.iter().enumerate() {
                let f = wg * pj;
                for i in 0..ns {
                    r[(i, j)] += f * col[i];
                }
            }
        }
        if p > 0 {
            kernel = &phi * &kernel;
        }
    }
    r
}

/// Panels of [0, span] with ρ̄H ≤ 2 (ρ̄ = `StateSpace::spectral_radius`): the panel length of
/// the composite quadratures ([`response_rows`], the stage march of the peak objective).
pub(crate) fn panel_count(ss: &StateSpace, span: f64) -> usize {
    ((ss.spectral_radius * span / 2.0).ceil() as usize).max(1)
}

/// e^{AH} and the kernel columns e^{AH(1 − x_g)} b (unweighted, 2N × nodes) of one panel of
/// length H at the Gauss nodes x_g ∈ [0, 1]: one panel's propagator and quadrature kernel.
pub(crate) fn panel_kernel(ss: &StateSpace, h: f64, x: &[f64]) -> (DMatrix<f64>, DMatrix<f64>) {
    let mut kernel = DMatrix::zeros(ss.b.len(), x.len());
    for (g, xg) in x.iter().enumerate() {
        let v = (&ss.a * (h * (1.0 - xg))).exp() * &ss.b;
        kernel.set_column(g, &v);
    }
    ((&ss.a * h).exp(), kernel)
}

/// Equality rows E c = f of a PSC: zero residual state (Eq. 20, scaled row by row), the
/// velocity row ∫ü = v_f (Eq. 21), and the boundary rows of semismooth (Eq. 22: ü(0) = ü(τ) = 0)
/// and smooth (Eq. 23: also zero jerk at both ends) commands.
#[derive(Debug, Clone)]
pub struct ExactRows {
    /// Scaled equality rows E.
    pub matrix: DMatrix<f64>,
    /// Their right-hand side f.
    pub rhs: DVector<f64>,
    /// Unscaled residual rows R(τ) (2N × (m+1)).
    pub residual: DMatrix<f64>,
}

/// The exact rows of a PSC with m + 1 coefficients at τ on the plant `ss`.
pub fn exact_rows(
    ss: &StateSpace,
    tau: f64,
    smoothness: Smoothness,
    m: usize,
    v_f: f64,
) -> ExactRows {
    exact_rows_from(residual_rows(ss, tau, m), tau, smoothness, m, v_f)
}

/// The exact rows of a PSC with m + 1 coefficients at τ whose residual rows R(τ) are
/// `residual` (a time-invariant plant's Eq. 20, or a hoisting stage's LTV rows).
pub fn exact_rows_from(
    residual: DMatrix<f64>,
    tau: f64,
    smoothness: Smoothness,
    m: usize,
    v_f: f64,
) -> ExactRows {
    let ns = residual.nrows();
    let nb = smoothness.boundary_rows();
    let mut e = DMatrix::zeros(ns + 1 + nb, m + 1);
    let mut f = DVector::zeros(ns + 1 + nb);
    for i in 0..ns {
        let row = residual.row(i);
        let scale = row.amax();
        if scale > 0.0 {
            e.set_row(i, &(row / scale));
        }
    }
    e.set_row(ns, &nalgebra::RowDVector::from_vec(basis::integral_row(m)));
    f[ns] = v_f / tau;
    if nb >= 2 {
        e.set_row(
            ns + 1,
            &nalgebra::RowDVector::from_vec(basis::values(0.0, m)),
        );
        e.set_row(
            ns + 2,
            &nalgebra::RowDVector::from_vec(basis::values(1.0, m)),
        );
    }
    if nb >= 4 {
        e.set_row(
            ns + 3,
            &nalgebra::RowDVector::from_vec(basis::derivatives(0.0, m)),
        );
        let d1 = basis::derivatives(1.0, m);
        let scale = crate::numeric::max_abs(d1.iter()).max(1.0);
        e.set_row(ns + 4, &(nalgebra::RowDVector::from_vec(d1) / scale));
        let d0 = e.row(ns + 3).amax().max(1.0);
        let r = e.row(ns + 3) / d0;
        e.set_row(ns + 3, &r);
    }
    ExactRows {
        matrix: e,
        rhs: f,
        residual,
    }
}

/// Minimal coefficient count of each smoothness level: 2N+1, 2N+3, 2N+5.
pub fn minimal_coefficients(coordinates: usize, smoothness: Smoothness) -> usize {
    2 * coordinates + 1 + smoothness.boundary_rows()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plant::{LinearModel, StateSpace};

    fn single_mode(omega: f64, zeta: f64, p: f64) -> StateSpace {
        LinearModel {
            m: DMatrix::identity(1, 1),
            c: DMatrix::from_element(1, 1, 2.0 * zeta * omega),
            k: DMatrix::from_element(1, 1, omega * omega),
            b: DVector::from_element(1, p),
        }
        .state_space()
    }

    /// Closed form for a constant input on one mode: ψ(τ) = (p/ω²)(1 − e^{−ζωτ}(cos ω_d τ + ζω/ω_d sin ω_d τ))
    /// and ψ̇(τ) = (p/ω_d) e^{−ζωτ} sin ω_d τ (the paper's A_i(1,1), A_i(2,1) of Eq. 11).
    #[test]
    fn constant_input_matches_eq11() {
        for &(w, z, tau) in &[(3.8, 0.0, 1.3), (7.7, 0.02, 2.1), (40.0, 0.1, 1.7)] {
            let ss = single_mode(w, z, 0.7);
            let r = residual_rows(&ss, tau, 3);
            // A partial interval of a constant input is the same closed form at t_end.
            let half = response_rows(&ss, 2.0 * tau, tau, 3);
            assert!((half[(0, 0)] - r[(0, 0)]).abs() < 1e-15);
            let wd = w * (1.0f64 - z * z).sqrt();
            let e = (-z * w * tau).exp();
            let psi =
                0.7 / (w * w) * (1.0 - e * ((wd * tau).cos() + z * w / wd * (wd * tau).sin()));
            let dpsi = 0.7 / wd * e * (wd * tau).sin();
            assert!(
                (r[(0, 0)] - psi).abs() < 1e-15 * (1.0 + 0.7 / (w * w)),
                "{} {}",
                r[(0, 0)],
                psi
            );
            assert!(
                (r[(1, 0)] - dpsi).abs() < 2e-15 * (0.7 / wd),
                "{} {}",
                r[(1, 0)],
                dpsi
            );
        }
    }

    /// Quadrature (state space, [`response_rows`]) against the closed form through spherical
    /// Bessel functions, column by column, on one undamped mode with ωτ = 43.7.
    #[test]
    fn legendre_columns_match_spherical_bessel_closed_form() {
        let (w, tau, m) = (23.0, 1.9, 14);
        let ss = single_mode(w, 0.0, 1.0);
        let quad = response_rows(&ss, tau, tau, m);
        let (i0, _) = mode_integrals(w, tau, m);
        for j in 0..=m {
            assert!(
                (quad[(1, j)] - i0[j].re).abs() < 1e-14,
                "j={j}: {} vs {}",
                quad[(1, j)],
                i0[j].re
            );
            assert!((quad[(0, j)] - i0[j].im / w).abs() < 1e-15, "j={j}");
        }
    }

    /// The two routes to R(τ) agree on undamped tanks with 5 and 9 sloshing modes.
    #[test]
    fn closed_form_rows_match_quadrature_on_tanks() {
        use crate::plant::{Plant, TankParams, TankPlant};
        for (modes, tau, m) in [(5usize, 1.29, 16usize), (9, 2.0, 30), (3, 0.73, 12)] {
            let plant = Plant::Tank(TankPlant::new(TankParams::paper(modes)));
            let ss = plant.linear().state_space();
            assert!(ss.modes.is_some());
            let closed = residual_rows(&ss, tau, m);
            let quad = response_rows(&ss, tau, tau, m);
            for i in 0..closed.nrows() {
                let scale = quad.row(i).amax();
                let diff = (closed.row(i) - quad.row(i)).amax();
                assert!(
                    diff <= 1e-12 * scale,
                    "n={modes} row {i}: {diff:e} of {scale:e}"
                );
            }
        }
    }

    #[test]
    fn spherical_bessel_known_values() {
        use std::f64::consts::PI;
        // z = π: j_0 = 0, j_1 = 1/π, j_2 = 3/π²
        let j = spherical_bessel(3, PI);
        assert!(
            j[0].abs() < 1e-15
                && (j[1] - 1.0 / PI).abs() < 1e-15
                && (j[2] - 3.0 / (PI * PI)).abs() < 1e-15
        );
        // z = 0.5: closed forms of j_0..j_2
        let z: f64 = 0.5;
        let j = spherical_bessel(2, z);
        let j2 = (3.0 / (z * z) - 1.0) * z.sin() / z - 3.0 * z.cos() / (z * z);
        assert!((j[0] - z.sin() / z).abs() < 1e-15 && (j[2] - j2).abs() < 1e-15);
        // large argument, high order: the recurrence j_{n−1} + j_{n+1} = (2n+1)/z j_n holds
        let j = spherical_bessel(40, 63.0);
        for n in 1..40 {
            assert!((j[n - 1] + j[n + 1] - (2.0 * n as f64 + 1.0) / 63.0 * j[n]).abs() < 1e-15);
        }
    }

    /// The closed-form ω-derivative I'_j against a central difference of I_j.
    #[test]
    fn mode_integral_derivative_matches_finite_difference() {
        let (w, tau, m) = (11.0, 1.4, 10);
        let (_, d) = mode_integrals(w, tau, m);
        let h = 1e-5;
        let (p, _) = mode_integrals(w + h, tau, m);
        let (q, _) = mode_integrals(w - h, tau, m);
        for j in 0..=m {
            let fd = (p[j] - q[j]) / (2.0 * h);
            assert!((fd - d[j]).norm() < 1e-8, "j={j}: {fd} vs {}", d[j]);
        }
    }
}
