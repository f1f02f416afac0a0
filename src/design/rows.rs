//! Exact PSC constraints as linear rows in the Legendre coefficients c of ü(s) = Σ c_j P̃_j(s).

use crate::command::basis;
use crate::plant::StateSpace;
use crate::problem::Smoothness;
use nalgebra::{DMatrix, DVector};

/// Residual state after the acceleration stage, x(τ) = ∫₀^τ e^{A(τ−t)} b ü(t) dt = R(τ) c:
/// the state-space form of the paper's Eq. 10–12, valid for any damping (non-proportional,
/// over- or critically damped alike). Column j is the response to P̃_j(t/τ).
pub fn residual_rows(ss: &StateSpace, tau: f64, m: usize) -> DMatrix<f64> {
    response_rows(ss, tau, tau, m)
}

/// State at time t_end ≤ τ of the acceleration stage from rest, x(t_end) = ∫₀^{t_end}
/// e^{A(t_end−t)} b ü(t) dt, as rows in the coefficients c (column j: response to P̃_j(t/τ)).
///
/// The integrand is entire, so composite Gauss–Legendre quadrature converges geometrically:
/// panels of length H with ρ(A)·H ≤ 2 and ⌈(m+1)/2⌉ + 14 nodes each make the truncation error
/// of the exponential factor below 3e-17 relative, while the polynomial factor is integrated
/// exactly. Kernel values come from G matrix exponentials e^{A H (1 − x_g)} b and powers of
/// e^{A H}, so no eigen-decomposition (and no diagonalisability) is needed.
pub fn response_rows(ss: &StateSpace, tau: f64, t_end: f64, m: usize) -> DMatrix<f64> {
    let ns = ss.b.len();
    let mut r = DMatrix::zeros(ns, m + 1);
    if t_end <= 0.0 {
        return r;
    }
    let panels = ((ss.spectral_radius * t_end / 2.0).ceil() as usize).max(1);
    let nodes = (m + 1).div_ceil(2) + 14;
    let h = t_end / panels as f64;
    let (x, w) = basis::gauss_legendre01(nodes);
    let phi = (&ss.a * h).exp();
    let mut kernel = DMatrix::zeros(ns, nodes);
    for g in 0..nodes {
        let v = (&ss.a * (h * (1.0 - x[g]))).exp() * &ss.b;
        kernel.set_column(g, &v);
    }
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

/// Equality rows E c = f of a PSC: zero residual state (Eq. 20, scaled row by row), the
/// velocity row ∫ü = v_f (Eq. 21), and the boundary rows of semismooth (Eq. 22: ü(0) = ü(τ) = 0)
/// and smooth (Eq. 23: also zero jerk at both ends) commands.
#[derive(Debug, Clone)]
pub struct ExactRows {
    pub matrix: DMatrix<f64>,
    pub rhs: DVector<f64>,
    /// Unscaled residual rows R(τ) (2N × (m+1)).
    pub residual: DMatrix<f64>,
}

pub fn exact_rows(
    ss: &StateSpace,
    tau: f64,
    smoothness: Smoothness,
    m: usize,
    v_f: f64,
) -> ExactRows {
    let residual = residual_rows(ss, tau, m);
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
        let scale = d1.iter().fold(0.0f64, |a, b| a.max(b.abs())).max(1.0);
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

    /// For an undamped mode ψ̇(τ) + iωψ(τ) = ∫₀^τ e^{iω(τ−t)} ü dt, and
    /// ∫₋₁¹ e^{−izx} P_j(x) dx = 2 (−i)^j j_j(z) (spherical Bessel function):
    /// an independent closed form for every Legendre column.
    #[test]
    fn legendre_columns_match_spherical_bessel_closed_form() {
        let (w, tau, m) = (23.0, 1.9, 14);
        let ss = single_mode(w, 0.0, 1.0);
        let r = residual_rows(&ss, tau, m);
        let z = w * tau / 2.0;
        let jn = spherical_bessel(m, z);
        for j in 0..=m {
            // ψ̇ + iωψ = I_j = τ ∫₀¹ e^{iωτ(1−s)} P̃_j(s) ds = τ e^{iz} (−i)^j j_j(z), z = ωτ/2
            let phase = z - std::f64::consts::FRAC_PI_2 * j as f64;
            let (re, im) = (tau * jn[j] * phase.cos(), tau * jn[j] * phase.sin());
            // ψ(τ) = (1/ω) Im I_j, ψ̇(τ) = Re I_j
            assert!(
                (r[(1, j)] - re).abs() < 1e-14,
                "j={j}: {} vs {}",
                r[(1, j)],
                re
            );
            assert!(
                (r[(0, j)] - im / w).abs() < 1e-15,
                "j={j}: {} vs {}",
                r[(0, j)],
                im / w
            );
        }
    }

    /// j_0..j_m by Miller's backward recurrence normalised with j_0 = sin z / z (z not near kπ here).
    fn spherical_bessel(m: usize, z: f64) -> Vec<f64> {
        let start = m + 40 + z as usize;
        let mut v = vec![0.0; start + 2];
        v[start] = 1e-300;
        for n in (1..=start).rev() {
            v[n - 1] = (2.0 * n as f64 + 1.0) / z * v[n] - v[n + 1];
        }
        let scale = (z.sin() / z) / v[0];
        v.truncate(m + 1);
        v.iter().map(|x| x * scale).collect()
    }
}
