//! Free decay: a sum of K damped sinusoids and an offset fitted to one signal,
//!
//! y(t) ≈ c + Σ_k e^{−σ_k τ} (a_k cos ω_k τ + b_k sin ω_k τ),  τ = t − t₀ (the first retained
//! sample),
//!
//! started from the matrix pencil's poles and refined by [`super::lm`]. K is given or chosen by
//! the Bayesian information criterion BIC = m ln(RSS/m) + p ln m (m samples, p = 4K + 1
//! parameters) over K = 1..=[`MAX_MODES`].

use super::lm::{LmFit, LmOptions, Residuals, levenberg_marquardt};
use super::spectrum::pencil_poles;
use nalgebra::{DMatrix, DVector};
use serde::Serialize;

/// Largest K the criterion tries (and `--modes` allows).
pub const MAX_MODES: usize = 8;
/// Most samples the pencil's Hankel matrix sees (the record is strided down to them).
pub const PENCIL_SAMPLES: usize = 600;
/// Fewest samples per period of the fastest identified mode.
pub const MIN_SAMPLES_PER_PERIOD: f64 = 20.0;

/// A value with its 95 % interval (value ± 1.96 standard errors, from the covariance).
#[derive(Debug, Clone, Copy, Serialize, PartialEq)]
pub struct Estimate {
    /// The estimate.
    pub value: f64,
    /// Its standard error.
    pub std_error: f64,
    /// [value − 1.96 σ, value + 1.96 σ].
    pub ci95: [f64; 2],
}

impl Estimate {
    /// The estimate `value` with variance `var`.
    pub fn new(value: f64, var: f64) -> Estimate {
        let s = var.max(0.0).sqrt();
        Estimate {
            value,
            std_error: s,
            ci95: [value - 1.96 * s, value + 1.96 * s],
        }
    }

    /// Whether `x` lies in the 95 % interval.
    pub fn covers(&self, x: f64) -> bool {
        self.ci95[0] <= x && x <= self.ci95[1]
    }

    fn scaled(self, k: f64) -> Estimate {
        Estimate {
            value: self.value * k,
            std_error: self.std_error * k,
            ci95: [self.ci95[0] * k, self.ci95[1] * k],
        }
    }
}

/// One identified mode.
#[derive(Debug, Clone, Serialize)]
pub struct Mode {
    /// Undamped natural frequency ω_n = √(σ² + ω_d²) (rad/s).
    pub omega_n_rad_per_s: Estimate,
    /// ω_n / 2π (Hz).
    pub f_n_hz: Estimate,
    /// Damped frequency ω_d (rad/s).
    pub omega_d_rad_per_s: Estimate,
    /// ω_d / 2π (Hz).
    pub f_d_hz: Estimate,
    /// ζ = σ/ω_n.
    pub damping_ratio: Estimate,
    /// Amplitude A at the first retained sample (the signal's unit): the mode is
    /// A e^{−στ} cos(ω_d τ + φ).
    pub amplitude: Estimate,
    /// Phase φ (rad, in (−π, π]) at the first retained sample.
    pub phase_rad: Estimate,
}

/// The fit of one signal.
#[derive(Debug, Clone, Serialize)]
pub struct DecayFit {
    /// The modes, by ascending frequency.
    pub modes: Vec<Mode>,
    /// The constant offset c (the signal's unit).
    pub offset: Estimate,
    /// √(RSS/m).
    pub residual_rms: f64,
    /// The BIC of each K tried (K = 1, 2, …), or only the given K.
    pub bic: Vec<f64>,
    /// LM steps of the chosen fit.
    pub iterations: usize,
    /// The fitted curve at each retained sample.
    #[serde(skip)]
    pub fitted: Vec<f64>,
}

struct Sinusoids<'a> {
    tau: &'a [f64],
    y: &'a [f64],
}

impl Sinusoids<'_> {
    fn value(p: &DVector<f64>, tau: f64) -> f64 {
        let mut v = p[0];
        for m in 0..(p.len() - 1) / 4 {
            let (a, b, s, w) = (p[1 + 4 * m], p[2 + 4 * m], p[3 + 4 * m], p[4 + 4 * m]);
            let (sn, cs) = (w * tau).sin_cos();
            v += (-s * tau).exp() * (a * cs + b * sn);
        }
        v
    }
}

impl Residuals for Sinusoids<'_> {
    fn residuals(&self, p: &DVector<f64>) -> Option<DVector<f64>> {
        Some(DVector::from_iterator(
            self.tau.len(),
            self.tau
                .iter()
                .zip(self.y)
                .map(|(&t, &y)| Self::value(p, t) - y),
        ))
    }

    fn jacobian(&self, p: &DVector<f64>) -> Option<DMatrix<f64>> {
        let mut j = DMatrix::zeros(self.tau.len(), p.len());
        for (i, &t) in self.tau.iter().enumerate() {
            j[(i, 0)] = 1.0;
            for m in 0..(p.len() - 1) / 4 {
                let (a, b, s, w) = (p[1 + 4 * m], p[2 + 4 * m], p[3 + 4 * m], p[4 + 4 * m]);
                let (sn, cs) = (w * t).sin_cos();
                let e = (-s * t).exp();
                j[(i, 1 + 4 * m)] = e * cs;
                j[(i, 2 + 4 * m)] = e * sn;
                j[(i, 3 + 4 * m)] = -t * e * (a * cs + b * sn);
                j[(i, 4 + 4 * m)] = t * e * (b * cs - a * sn);
            }
        }
        Some(j)
    }
}

/// Linear least squares of the offset and each pole's cosine and sine amplitudes:
/// the full parameter vector [c, a₁, b₁, σ₁, ω₁, …].
fn with_amplitudes(tau: &[f64], y: &[f64], poles: &[(f64, f64)]) -> Option<DVector<f64>> {
    let n = 1 + 2 * poles.len();
    let x = DMatrix::from_fn(tau.len(), n, |i, k| {
        if k == 0 {
            return 1.0;
        }
        let (s, w) = poles[(k - 1) / 2];
        let e = (-s * tau[i]).exp();
        if (k - 1) % 2 == 0 {
            e * (w * tau[i]).cos()
        } else {
            e * (w * tau[i]).sin()
        }
    });
    let coef = x
        .svd(true, true)
        .solve(&DVector::from_column_slice(y), 1e-12)
        .ok()?;
    let mut p = vec![coef[0]];
    for (m, &(s, w)) in poles.iter().enumerate() {
        p.extend([coef[1 + 2 * m], coef[2 + 2 * m], s, w]);
    }
    Some(DVector::from_vec(p))
}

/// Start values for K modes: pencil poles of order 2K + 2 (the extra pair soaks up the offset
/// and noise), the K pairs of largest amplitude kept.
fn start(tau: &[f64], y: &[f64], dt: f64, k: usize) -> Result<DVector<f64>, String> {
    let stride = y.len().div_ceil(PENCIL_SAMPLES).max(1);
    let mean = y.iter().sum::<f64>() / y.len() as f64;
    let strided: Vec<f64> = y.iter().step_by(stride).map(|v| v - mean).collect();
    let nyquist = std::f64::consts::PI / (dt * stride as f64);
    let mut poles: Vec<(f64, f64)> = pencil_poles(&strided, dt * stride as f64, 2 * k + 2)
        .into_iter()
        .filter(|&(s, w)| s.is_finite() && w > 0.0 && w < 0.95 * nyquist && s > -w)
        .collect();
    if poles.len() < k {
        return Err(format!(
            "the spectral start finds {} oscillating modes, fewer than the {k} asked for",
            poles.len()
        ));
    }
    let p = with_amplitudes(tau, y, &poles).ok_or("the start amplitudes cannot be solved")?;
    let amp = |m: usize| p[1 + 4 * m].hypot(p[2 + 4 * m]);
    let mut order: Vec<usize> = (0..poles.len()).collect();
    order.sort_by(|&a, &b| amp(b).total_cmp(&amp(a)));
    let mut kept: Vec<(f64, f64)> = order[..k].iter().map(|&m| poles[m]).collect();
    kept.sort_by(|a, b| a.1.total_cmp(&b.1));
    poles.clear();
    with_amplitudes(tau, y, &kept).ok_or_else(|| "the start amplitudes cannot be solved".into())
}

fn fit_k(tau: &[f64], y: &[f64], dt: f64, k: usize) -> Result<LmFit, String> {
    let p0 = start(tau, y, dt, k)?;
    levenberg_marquardt(&Sinusoids { tau, y }, p0, LmOptions::default())
}

/// Fits `modes` damped sinusoids (or chooses K by BIC) to samples `y` at times `t` (uniform
/// step `dt`); `Err` says why no fit is possible.
pub fn fit_decay(t: &[f64], y: &[f64], modes: Option<usize>) -> Result<DecayFit, String> {
    let t0 = t[0];
    let tau: Vec<f64> = t.iter().map(|x| x - t0).collect();
    let dt = tau[tau.len() - 1] / (tau.len() - 1) as f64;
    let m = y.len() as f64;
    // residuals below 1e-9 of the peak are rounding, not signal: BIC does not reward them
    let floor = m * (1e-9 * crate::numeric::max_abs(y)).powi(2);
    let ks: Vec<usize> = match modes {
        Some(k) => vec![k],
        None => (1..=MAX_MODES).collect(),
    };
    let mut best: Option<(f64, LmFit)> = None;
    let mut bic = Vec::new();
    let mut last_err = String::new();
    for &k in &ks {
        match fit_k(&tau, y, dt, k) {
            Ok(f) => {
                let p = (4 * k + 1) as f64;
                let b = m * (f.rss().max(floor) / m).max(f64::MIN_POSITIVE).ln() + p * m.ln();
                bic.push(b);
                if best.as_ref().is_none_or(|(bb, _)| b < *bb) {
                    best = Some((b, f));
                }
            }
            Err(e) => {
                last_err = e;
                if modes.is_none() {
                    break; // fewer oscillating poles than K: larger K cannot do better
                }
            }
        }
    }
    let (_, fit) = best.ok_or(last_err)?;
    summarise(&fit, &tau, bic)
}

fn summarise(fit: &LmFit, tau: &[f64], bic: Vec<f64>) -> Result<DecayFit, String> {
    let p = &fit.params;
    let cov = fit
        .covariance()
        .ok_or("the fit's Jacobian is singular: the modes are not identifiable from this record")?;
    let cov = &cov;
    let var = |g: &[(usize, f64)]| {
        g.iter()
            .flat_map(|&(i, gi)| g.iter().map(move |&(j, gj)| gi * gj * cov[(i, j)]))
            .sum::<f64>()
    };
    let two_pi = 2.0 * std::f64::consts::PI;
    let mut modes = Vec::new();
    for k in 0..(p.len() - 1) / 4 {
        let (ia, ib, is, iw) = (1 + 4 * k, 2 + 4 * k, 3 + 4 * k, 4 + 4 * k);
        let (a, b, s, w) = (p[ia], p[ib], p[is], p[iw]);
        let wn = s.hypot(w);
        let amp = a.hypot(b);
        let wd = Estimate::new(w.abs(), cov[(iw, iw)]);
        let wn_e = Estimate::new(wn, var(&[(is, s / wn), (iw, w / wn)]));
        modes.push(Mode {
            omega_n_rad_per_s: wn_e,
            f_n_hz: wn_e.scaled(1.0 / two_pi),
            omega_d_rad_per_s: wd,
            f_d_hz: wd.scaled(1.0 / two_pi),
            damping_ratio: Estimate::new(
                s / wn,
                var(&[(is, w * w / wn.powi(3)), (iw, -s * w / wn.powi(3))]),
            ),
            amplitude: Estimate::new(amp, var(&[(ia, a / amp), (ib, b / amp)])),
            phase_rad: Estimate::new(
                (-b).atan2(a),
                var(&[(ia, b / (amp * amp)), (ib, -a / (amp * amp))]),
            ),
        });
    }
    modes.sort_by(|x, y| {
        x.omega_n_rad_per_s
            .value
            .total_cmp(&y.omega_n_rad_per_s.value)
    });
    let fitted = tau.iter().map(|&t| Sinusoids::value(p, t)).collect();
    Ok(DecayFit {
        modes,
        offset: Estimate::new(p[0], cov[(0, 0)]),
        residual_rms: (fit.rss() / tau.len() as f64).sqrt(),
        bic,
        iterations: fit.iterations,
        fitted,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::identify::spectrum::log_decrement_damping;
    use std::f64::consts::PI;

    /// Noise-free single mode: ζ to 1e-8 of the truth, and the log decrement of the same
    /// samples (an independent route) within 1e-3.
    #[test]
    fn single_noise_free_mode_to_1e_8_and_the_log_decrement() {
        let (wn, z, amp, phi) = (2.0 * PI * 1.3, 0.02, 0.7, 0.4);
        let (s, wd) = (z * wn, wn * (1.0 - z * z).sqrt());
        let t: Vec<f64> = (0..1500).map(|k| 0.37 + k as f64 * 0.005).collect();
        let y: Vec<f64> = t
            .iter()
            .map(|t| amp * (-s * (t - 0.37)).exp() * (wd * (t - 0.37) + phi).cos())
            .collect();
        let f = fit_decay(&t, &y, Some(1)).unwrap();
        let m = &f.modes[0];
        assert!(
            (m.damping_ratio.value - z).abs() < 1e-8,
            "{}",
            m.damping_ratio.value
        );
        assert!((m.omega_n_rad_per_s.value - wn).abs() < 1e-8 * wn);
        assert!((m.omega_d_rad_per_s.value - wd).abs() < 1e-8 * wd);
        assert!((m.amplitude.value - amp).abs() < 1e-8 && (m.phase_rad.value - phi).abs() < 1e-8);
        let ld = log_decrement_damping(&y).unwrap();
        assert!((ld - m.damping_ratio.value).abs() < 1e-3 * z, "{ld}");
        // BIC on the same record picks one mode
        assert_eq!(fit_decay(&t, &y, None).unwrap().modes.len(), 1);
    }
}
