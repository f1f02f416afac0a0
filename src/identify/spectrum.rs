//! Spectral views of a record and the two classical damping estimates, kept as independent
//! routes beside the least-squares fit: the power spectrum (a direct DFT at chosen
//! frequencies), the half-power bandwidth and the logarithmic decrement.

use nalgebra::{DMatrix, DVector};

/// |Σ y_k e^{−iωt_k} Δt|² at each ω of `omegas` (rad/s): the power spectrum of a sampled
/// record by a direct DFT (O(samples × frequencies); the plot evaluates a few hundred points).
pub fn power_spectrum(t: &[f64], y: &[f64], omegas: &[f64]) -> Vec<f64> {
    let dt = if t.len() > 1 {
        (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64
    } else {
        1.0
    };
    omegas
        .iter()
        .map(|&w| {
            let (mut re, mut im) = (0.0, 0.0);
            for (tk, yk) in t.iter().zip(y) {
                let (s, c) = (w * (tk - t[0])).sin_cos();
                re += yk * c;
                im -= yk * s;
            }
            (re * re + im * im) * dt * dt
        })
        .collect()
}

/// The damping ratio from the half-power bandwidth of a *power* spectrum |H(ω)|²:
/// ζ ≈ (ω₂ − ω₁)/(2ω_peak), ω₁ < ω_peak < ω₂ where the spectrum falls to `level` × its peak
/// (linear interpolation between grid points). `None` when the spectrum does not fall to that
/// level on both sides of its peak.
///
/// **The level of a power spectrum is 1/2** (`level = 0.5`, −3 dB). 1/√2 is the half-power
/// level of an *amplitude* spectrum |H|; cutting a power spectrum at peak/√2 measures the width
/// where |H| = peak·2^{−1/4}, which is √(√2 − 1) ≈ 0.644 of the true half-power width: ζ comes
/// out about 35 % low (a true ζ = 0.05 reads 0.032), the error of helpers that mix the two.
///
/// ```
/// use psc::internals::identify::spectrum::half_power_damping;
/// let (wn, z) = (2.0_f64, 0.03);
/// let w: Vec<f64> = (0..20001).map(|i| 1.5 + i as f64 * 1e-4).collect();
/// let p: Vec<f64> = w.iter().map(|x| 1.0 / ((wn * wn - x * x).powi(2) + (2.0 * z * wn * x).powi(2))).collect();
/// assert!((half_power_damping(&w, &p, 0.5).unwrap() / z - 1.0).abs() < 0.01);
/// assert!((half_power_damping(&w, &p, 0.5f64.sqrt()).unwrap() / z - 0.644).abs() < 0.01);
/// ```
pub fn half_power_damping(omegas: &[f64], power: &[f64], level: f64) -> Option<f64> {
    let (k, &peak) = power.iter().enumerate().max_by(|a, b| a.1.total_cmp(b.1))?;
    let cut = level * peak;
    let cross = |i: usize, j: usize| {
        // power[i] ≥ cut > power[j]: linear interpolation
        let f = (power[i] - cut) / (power[i] - power[j]);
        omegas[i] + f * (omegas[j] - omegas[i])
    };
    let lo = (0..k)
        .rev()
        .find(|&i| power[i] < cut)
        .map(|i| cross(i + 1, i))?;
    let hi = (k + 1..power.len())
        .find(|&i| power[i] < cut)
        .map(|i| cross(i - 1, i))?;
    Some((hi - lo) / (2.0 * omegas[k]))
}

/// The damping ratio from the logarithmic decrement of a single-mode free decay:
/// δ = ln(y_a / y_b)/n over the first and last of n + 1 successive positive peaks (each
/// located by a parabola through the three samples around it), ζ = δ/√(4π² + δ²). For
/// y = A e^{−σt} cos(ω_d t + φ) the peaks one period apart are in the exact ratio e^{−σ·2π/ω_d},
/// so the estimate is exact up to the peak location. `None` with fewer than two peaks.
pub fn log_decrement_damping(y: &[f64]) -> Option<f64> {
    let mut peaks = Vec::new();
    for k in 1..y.len().saturating_sub(1) {
        if y[k] > 0.0 && y[k] > y[k - 1] && y[k] >= y[k + 1] {
            // parabola through (−1, y[k−1]), (0, y[k]), (1, y[k+1])
            let a = 0.5 * (y[k - 1] + y[k + 1]) - y[k];
            let b = 0.5 * (y[k + 1] - y[k - 1]);
            let x = if a < 0.0 { -b / (2.0 * a) } else { 0.0 };
            peaks.push(y[k] + b * x + a * x * x);
        }
    }
    if peaks.len() < 2 {
        return None;
    }
    let n = (peaks.len() - 1) as f64;
    let delta = (peaks[0] / peaks[peaks.len() - 1]).ln() / n;
    Some(delta / (4.0 * std::f64::consts::PI.powi(2) + delta * delta).sqrt())
}

/// Poles of a sampled sum of damped exponentials by the matrix pencil method (Hua & Sarkar
/// 1990): the Hankel matrix of the samples, its `order` leading right singular vectors V, and
/// the eigenvalues z of V₁⁺V₂ (V without its last / first row). Returns (σ, ω_d) of each
/// complex pole with ω_d > 0, z = e^{(−σ + iω_d)·dt}.
pub fn pencil_poles(y: &[f64], dt: f64, order: usize) -> Vec<(f64, f64)> {
    let n = y.len();
    let l = n / 3;
    if order == 0 || l <= order || n - l <= order {
        return Vec::new();
    }
    let hankel = DMatrix::from_fn(n - l, l + 1, |i, j| y[i + j]);
    let svd = hankel.svd(false, true);
    let Some(vt) = svd.v_t else {
        return Vec::new();
    };
    // singular values come sorted in decreasing order
    let mut idx: Vec<usize> = (0..svd.singular_values.len()).collect();
    idx.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let v = DMatrix::from_fn(l + 1, order, |i, k| vt[(idx[k], i)]);
    let v1 = v.rows(0, l).into_owned();
    let v2 = v.rows(1, l).into_owned();
    let Ok(pinv) = v1.pseudo_inverse(1e-12) else {
        return Vec::new();
    };
    let a = pinv * v2;
    let z: DVector<nalgebra::Complex<f64>> = a.complex_eigenvalues();
    z.iter()
        .filter(|z| z.im > 0.0 && z.norm() > 0.0)
        .map(|z| (-z.norm().ln() / dt, z.im.atan2(z.re) / dt))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    /// The power spectrum of psc's sampled impulse response of one mode, h(t) = e^{−σt}
    /// sin(ω_d t)/ω_d, against the half-power rule: ζ to 1 % at peak/2 for ζ in 0.02–0.05, and
    /// the ~−35 % bias at peak/√2 that the documentation warns of.
    #[test]
    fn half_power_width_at_half_and_the_root_two_bias() {
        for z in [0.02, 0.03, 0.04, 0.05] {
            let wn = 2.0 * PI;
            let (s, wd) = (z * wn, wn * (1.0 - z * z).sqrt());
            let dt = 0.01;
            // long enough for the response to decay to e^{−20} (no truncation ripple)
            let t: Vec<f64> = (0..(20.0 / (s * dt)) as usize)
                .map(|k| k as f64 * dt)
                .collect();
            let h: Vec<f64> = t
                .iter()
                .map(|t| (-s * t).exp() * (wd * t).sin() / wd)
                .collect();
            let w: Vec<f64> = (0..1201)
                .map(|i| wn * (0.75 + i as f64 * 0.5 / 1200.0))
                .collect();
            let p = power_spectrum(&t, &h, &w);
            let good = half_power_damping(&w, &p, 0.5).unwrap();
            assert!((good / z - 1.0).abs() < 0.01, "ζ {z}: {good}");
            let biased = half_power_damping(&w, &p, 0.5f64.sqrt()).unwrap();
            let bias = biased / z - 1.0;
            assert!((-0.38..=-0.33).contains(&bias), "ζ {z}: bias {bias}");
        }
    }

    #[test]
    fn pencil_finds_two_noise_free_poles() {
        let dt = 0.01;
        let y: Vec<f64> = (0..600)
            .map(|k| {
                let t = k as f64 * dt;
                (-0.1 * t).exp() * (5.0 * t + 0.3).cos() + 0.5 * (-0.6 * t).exp() * (17.0 * t).sin()
            })
            .collect();
        let mut p = pencil_poles(&y, dt, 4);
        p.sort_by(|a, b| a.1.total_cmp(&b.1));
        assert_eq!(p.len(), 2);
        assert!(
            (p[0].0 - 0.1).abs() < 1e-8 && (p[0].1 - 5.0).abs() < 1e-8,
            "{p:?}"
        );
        assert!(
            (p[1].0 - 0.6).abs() < 1e-8 && (p[1].1 - 17.0).abs() < 1e-8,
            "{p:?}"
        );
    }
}
