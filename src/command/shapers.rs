//! Classical input shapers (impulse sequences) for residual-vibration suppression.
//!
//! Implements the zero-vibration family (ZV, ZVD, ZVDD, after Singer & Seering), the
//! modified ZV shaper (MZV, Singhose) and the extra-insensitive family (EI, two-hump EI,
//! three-hump EI, after Singhose, Seering & Singer; exact on damped modes, `exact_ei`), plus the residual-vibration ratio
//! `V(ω, ζ)`, sequence convolution for multi-mode shaping, shaping of step-sum signals and a
//! numerical insensitivity-band search.
//!
//! Conventions: angular frequencies in rad/s, times in s, `T_d = 2π/(ω√(1−ζ²))` is the
//! damped period of the design mode and `K = exp(−ζπ/√(1−ζ²))` the decay over half a damped
//! period.

use std::f64::consts::PI;

mod exact_ei;

/// Two impulses closer than this (s) are merged into one.
const MERGE_EPS: f64 = 1e-12;

/// Most impulses of a multi-mode shaper, counted before convolving as Π k_i (k_i the
/// impulses of mode i's shaper, before merging coincident ones): a multi-mode shaper grows
/// as k^modes, and its simulation costs about linearly in its impulses (ZV on 15 modes,
/// 2^15 impulses: about 3 s per simulation; see the README's input bounds).
pub const MAX_IMPULSES: u64 = 32_768;

/// Π of `counts`, or `None` on u64 overflow.
pub fn impulse_product(counts: impl IntoIterator<Item = u64>) -> Option<u64> {
    counts.into_iter().try_fold(1u64, |p, k| p.checked_mul(k))
}

/// An impulse sequence: amplitudes sum to 1, times ascending from 0 (s).
#[derive(Debug, Clone, PartialEq)]
pub struct Shaper {
    /// Impulse amplitudes (dimensionless, sum to 1).
    pub amplitudes: Vec<f64>,
    /// Impulse times (s), ascending, the first is 0.
    pub times: Vec<f64>,
}

/// The classical shaper families.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ShaperKind {
    /// Zero vibration: 2 impulses over half a period.
    Zv,
    /// Modified zero vibration (Singhose): 3 impulses at 0, 3/8 and 3/4 of a period.
    Mzv,
    /// Zero vibration and derivative: 3 impulses over one period.
    Zvd,
    /// Zero vibration, derivative and second derivative: 4 impulses over 1.5 periods.
    Zvdd,
    /// Extra insensitive: 3 impulses over one period, `V(ω_design) = v_tol`.
    Ei,
    /// Two-hump extra insensitive: 4 impulses over 1.5 periods.
    TwoHumpEi,
    /// Three-hump extra insensitive: 5 impulses over 2 periods.
    ThreeHumpEi,
}

impl ShaperKind {
    /// All kinds, in order of increasing duration / robustness.
    pub const ALL: [ShaperKind; 7] = [
        ShaperKind::Zv,
        ShaperKind::Mzv,
        ShaperKind::Zvd,
        ShaperKind::Ei,
        ShaperKind::Zvdd,
        ShaperKind::TwoHumpEi,
        ShaperKind::ThreeHumpEi,
    ];

    /// Parses `"zv"`, `"mzv"`, `"zvd"`, `"zvdd"`, `"ei"`, `"2hump_ei"`, `"3hump_ei"`
    /// (exact, lower case).
    pub fn parse(name: &str) -> Option<Self> {
        match name {
            "zv" => Some(ShaperKind::Zv),
            "mzv" => Some(ShaperKind::Mzv),
            "zvd" => Some(ShaperKind::Zvd),
            "zvdd" => Some(ShaperKind::Zvdd),
            "ei" => Some(ShaperKind::Ei),
            "2hump_ei" => Some(ShaperKind::TwoHumpEi),
            "3hump_ei" => Some(ShaperKind::ThreeHumpEi),
            _ => None,
        }
    }

    /// The name accepted by [`ShaperKind::parse`].
    pub fn name(self) -> &'static str {
        match self {
            ShaperKind::Zv => "zv",
            ShaperKind::Mzv => "mzv",
            ShaperKind::Zvd => "zvd",
            ShaperKind::Zvdd => "zvdd",
            ShaperKind::Ei => "ei",
            ShaperKind::TwoHumpEi => "2hump_ei",
            ShaperKind::ThreeHumpEi => "3hump_ei",
        }
    }

    /// Largest damping ratio at which the shaper exists (for `v_tol` = 5 %, the tolerance
    /// psc's baselines use); `None`: every ζ in [0, 1).
    ///
    /// The EI family is continued in ζ from its undamped closed form. Criterion: its upper
    /// outer zero (the exact zero above the design frequency that bounds the insensitive
    /// band) stays within 10·ω_m. That zero runs off to infinity, and the branch ends, at
    /// ζ ≈ 0.69 (EI), 0.45 (two-hump) and 0.32 (three-hump); it crosses 10·ω_m between
    /// 0.65 and 0.66, 0.42 and 0.43, 0.30 and 0.31. (Klipper caps the curve fits at 0.4,
    /// 0.3 and 0.2.)
    pub fn max_damping_ratio(self) -> Option<f64> {
        match self {
            ShaperKind::Ei => Some(0.65),
            ShaperKind::TwoHumpEi => Some(0.42),
            ShaperKind::ThreeHumpEi => Some(0.30),
            _ => None,
        }
    }

    /// Number of impulses of the single-mode shaper (for `v_tol` > 0).
    pub fn impulse_count(self) -> u64 {
        match self {
            ShaperKind::Zv => 2,
            ShaperKind::Mzv | ShaperKind::Zvd | ShaperKind::Ei => 3,
            ShaperKind::Zvdd | ShaperKind::TwoHumpEi => 4,
            ShaperKind::ThreeHumpEi => 5,
        }
    }

    /// Whether the design uses the vibration tolerance `v_tol` (the EI family).
    pub(crate) fn uses_v_tol(self) -> bool {
        matches!(
            self,
            ShaperKind::Ei | ShaperKind::TwoHumpEi | ShaperKind::ThreeHumpEi
        )
    }
}

impl Shaper {
    /// Design for one mode: natural frequency `omega` (rad/s), damping ratio `zeta`
    /// (0 ≤ ζ < 1); EI variants use `v_tol` (e.g. 0.05), the others ignore it.
    ///
    /// Impulse `j` sits at `j·s·T_d` (spacing `s = 1/2` of the damped period, `3/8` for MZV)
    /// and its undamped amplitude is weighted by `K_s^j`, `K_s = exp(−2πsζ/√(1−ζ²))` (the
    /// decay of the mode over one spacing), then the sequence is normalised to sum 1.
    ///
    /// * ZV, MZV, ZVD, ZVDD: this is the exact damped design, `V(ω, ζ) = 0` at the design mode
    ///   (and for ZVD/ZVDD also its ω-derivatives).
    /// * EI, two-hump EI, three-hump EI: at ζ = 0 the undamped closed forms (Singhose
    ///   1994/1997). At ζ > 0 the exact damped shaper, solved from its defining conditions by
    ///   Newton's method continued in ζ from the closed form (module `exact_ei`): EI has
    ///   impulses at 0, t₂ and T_d with `V(ω) = v_tol` and exact zeros on either side; the
    ///   hump shapers have every time free, humps of height `v_tol` with zero slope and exact
    ///   zeros between and outside them. They exist up to
    ///   [`ShaperKind::max_damping_ratio`] (for `v_tol` = 5 %).
    ///
    /// # Panics
    /// If `omega` is not finite and positive, `zeta` not in `[0, 1)`, (EI family) `v_tol`
    /// not in `[0, 1)`, or the EI-family shaper does not exist at `zeta` (see
    /// [`Shaper::try_design`]).
    ///
    /// ```
    /// use psc::internals::command::shapers::{Shaper, ShaperKind, insensitivity_band};
    /// // ZV on ω = 2 rad/s, ζ = 0.1: amplitudes 1/(1+K), K/(1+K) at 0 and half the damped period.
    /// let (w, z) = (2.0f64, 0.1f64);
    /// let s = Shaper::design(ShaperKind::Zv, w, z, 0.05);
    /// let k = (-z * std::f64::consts::PI / (1.0 - z * z).sqrt()).exp();
    /// assert!((s.amplitudes[0] - 1.0 / (1.0 + k)).abs() < 1e-15 && (s.amplitudes[1] - k / (1.0 + k)).abs() < 1e-15);
    /// assert!((s.times[1] - std::f64::consts::PI / (w * (1.0 - z * z).sqrt())).abs() < 1e-15);
    /// // Undamped ZV: V(r) = |cos(π r/2)| ≤ 0.05 for r within 1 ± (2/π) asin(0.05)
    /// let (lo, hi) = insensitivity_band(&Shaper::design(ShaperKind::Zv, w, 0.0, 0.05), w, 0.05);
    /// let half = 2.0 / std::f64::consts::PI * 0.05f64.asin();
    /// assert!((lo - (1.0 - half)).abs() < 1e-6 && (hi - (1.0 + half)).abs() < 1e-6);
    /// ```
    pub fn design(kind: ShaperKind, omega: f64, zeta: f64, v_tol: f64) -> Shaper {
        Self::try_design(kind, omega, zeta, v_tol).unwrap_or_else(|e| panic!("shaper design: {e}"))
    }

    /// As [`Shaper::design`], with an `Err` (why) where the continuation of an EI-family
    /// shaper from ζ = 0 fails to reach `zeta` (its branch has ended: for `v_tol` = 5 % at
    /// ζ ≈ 0.69, 0.45, 0.32; psc's baselines stop earlier, at
    /// [`ShaperKind::max_damping_ratio`]). Panics on the same out-of-domain arguments as
    /// [`Shaper::design`].
    pub fn try_design(
        kind: ShaperKind,
        omega: f64,
        zeta: f64,
        v_tol: f64,
    ) -> Result<Shaper, String> {
        assert!(
            omega.is_finite() && omega > 0.0,
            "shaper design: omega must be finite and > 0, got {omega}"
        );
        assert!(
            (0.0..1.0).contains(&zeta),
            "shaper design: zeta must be in [0, 1), got {zeta}"
        );
        if kind.uses_v_tol() {
            assert!(
                (0.0..1.0).contains(&v_tol),
                "shaper design: v_tol must be in [0, 1), got {v_tol}"
            );
        }
        if kind.uses_v_tol() && zeta > 0.0 {
            return exact_ei::design(kind, zeta, v_tol)
                .map(|(amplitudes, times)| Shaper {
                    amplitudes,
                    times: times.iter().map(|t| t / omega).collect(),
                })
                .ok_or_else(|| {
                    format!(
                        "{} does not exist at damping ratio {zeta} (V_tol = {v_tol}): the continuation from ζ = 0 loses its upper outer zero",
                        kind.name()
                    )
                });
        }
        let df = (1.0 - zeta * zeta).sqrt();
        let t_d = 2.0 * PI / (omega * df);
        // (undamped amplitudes, spacing as a fraction of the damped period)
        let (base, spacing): (Vec<f64>, f64) = match kind {
            ShaperKind::Zv => (vec![1.0, 1.0], 0.5),
            ShaperKind::Zvd => (vec![1.0, 2.0, 1.0], 0.5),
            ShaperKind::Zvdd => (vec![1.0, 3.0, 3.0, 1.0], 0.5),
            ShaperKind::Mzv => {
                // Phases 0, 3π/4, 3π/2: a1 (1 − i) + a2 e^{i3π/4} = 0  ⇔  a2 = √2 a1.
                let a1 = 1.0 - 1.0 / 2f64.sqrt();
                let a2 = 2f64.sqrt() - 1.0;
                (vec![a1, a2, a1], 0.375)
            }
            ShaperKind::Ei => {
                let v = v_tol;
                (vec![(1.0 + v) / 4.0, (1.0 - v) / 2.0, (1.0 + v) / 4.0], 0.5)
            }
            ShaperKind::TwoHumpEi => {
                let (a1, a2) = exact_ei::two_hump_amplitudes(v_tol);
                (vec![a1, a2, a2, a1], 0.5)
            }
            ShaperKind::ThreeHumpEi => {
                let (a1, a2, a3) = exact_ei::three_hump_amplitudes(v_tol);
                (vec![a1, a2, a3, a2, a1], 0.5)
            }
        };
        let k = (-2.0 * PI * spacing * zeta / df).exp();
        let mut w = 1.0;
        let mut amplitudes = Vec::with_capacity(base.len());
        let mut times = Vec::with_capacity(base.len());
        for (j, a) in base.iter().enumerate() {
            amplitudes.push(a * w);
            times.push(j as f64 * spacing * t_d);
            w *= k;
        }
        let sum: f64 = amplitudes.iter().sum();
        for a in &mut amplitudes {
            *a /= sum;
        }
        // Drop zero-amplitude impulses (only the degenerate v_tol = 0 two-hump EI) and
        // re-anchor at t = 0.
        let mut s = Shaper { amplitudes, times };
        s.drop_zero_impulses();
        Ok(s)
    }

    fn drop_zero_impulses(&mut self) {
        let keep: Vec<(f64, f64)> = self
            .times
            .iter()
            .zip(&self.amplitudes)
            .filter(|(_, a)| **a != 0.0)
            .map(|(&t, &a)| (t, a))
            .collect();
        let t0 = keep.first().map_or(0.0, |p| p.0);
        self.times = keep.iter().map(|p| p.0 - t0).collect();
        self.amplitudes = keep.iter().map(|p| p.1).collect();
    }

    /// Convolution of two sequences (multi-mode shaping); merge impulses at equal times
    /// (|Δt| < 1e-12). The result's amplitudes sum to the product of the two sums (1 for
    /// normalised shapers) and its duration is the sum of the durations.
    pub(crate) fn convolve(&self, other: &Shaper) -> Shaper {
        let mut imp = Vec::with_capacity(self.times.len() * other.times.len());
        for (&ti, &ai) in self.times.iter().zip(&self.amplitudes) {
            for (&tj, &aj) in other.times.iter().zip(&other.amplitudes) {
                imp.push((ti + tj, ai * aj));
            }
        }
        let merged = sort_merge(imp);
        Shaper {
            times: merged.iter().map(|p| p.0).collect(),
            amplitudes: merged.iter().map(|p| p.1).collect(),
        }
    }

    /// The convolution of every part (multi-mode shaping), merging coincident impulses after
    /// each step; `Err(count)` without convolving when Π of the parts' impulse counts exceeds
    /// [`MAX_IMPULSES`] (`u64::MAX` on overflow).
    pub(crate) fn convolve_all(parts: &[Shaper]) -> Result<Shaper, u64> {
        let count = impulse_product(parts.iter().map(|s| s.times.len() as u64));
        match count {
            Some(c) if c <= MAX_IMPULSES => {}
            c => return Err(c.unwrap_or(u64::MAX)),
        }
        let first = parts.first().cloned().unwrap_or(Shaper {
            amplitudes: vec![1.0],
            times: vec![0.0],
        });
        Ok(parts[1.min(parts.len())..]
            .iter()
            .fold(first, |acc, s| acc.convolve(s)))
    }

    /// Time of the last impulse (s); 0 for an empty sequence.
    pub fn duration(&self) -> f64 {
        self.times.last().copied().unwrap_or(0.0)
    }

    /// Residual vibration ratio `V(ω, ζ)` of the sequence on a mode of natural frequency
    /// `omega` (rad/s) and damping ratio `zeta`: the amplitude of the vibration left after
    /// the last impulse relative to that left by a single unit impulse,
    ///
    /// `V = e^{−ζω t_N} √((Σ A_j e^{ζω t_j} cos ω_d t_j)² + (Σ A_j e^{ζω t_j} sin ω_d t_j)²) / Σ A_j`,
    /// `ω_d = ω√(1−ζ²)`. (Evaluated as `Σ A_j e^{−ζω (t_N − t_j)}…` to avoid overflow.)
    pub fn residual(&self, omega: f64, zeta: f64) -> f64 {
        let t_n = self.duration();
        let wd = omega * (1.0 - zeta * zeta).sqrt();
        let (mut c, mut s, mut sum) = (0.0, 0.0, 0.0);
        for (&t, &a) in self.times.iter().zip(&self.amplitudes) {
            let w = a * (-zeta * omega * (t_n - t)).exp();
            c += w * (wd * t).cos();
            s += w * (wd * t).sin();
            sum += a;
        }
        (c * c + s * s).sqrt() / sum
    }

    /// Apply to a piecewise-constant-in-time signal given as a sum of steps: returns the
    /// shaped steps.
    ///
    /// Input: steps `(time, jump)` — e.g. bang–coast–bang acceleration `a_max` at 0, `−a_max`
    /// at `t1`, `−a_max` at `t1+tc`, `+a_max` at `2t1+tc`.
    /// Output: all `(time + t_j, jump·A_j)`, sorted by time, equal times (|Δt| < 1e-12)
    /// merged; merged steps whose jump is exactly 0 are dropped.
    pub(crate) fn shape_steps(&self, steps: &[(f64, f64)]) -> Vec<(f64, f64)> {
        let mut out = Vec::with_capacity(steps.len() * self.times.len());
        for &(ts, jump) in steps {
            for (&tj, &aj) in self.times.iter().zip(&self.amplitudes) {
                out.push((ts + tj, jump * aj));
            }
        }
        let mut merged = sort_merge(out);
        merged.retain(|p| p.1 != 0.0);
        merged
    }
}

/// Sorts `(time, value)` pairs by time and sums values whose times are within `MERGE_EPS`
/// of the first time of their group.
fn sort_merge(mut v: Vec<(f64, f64)>) -> Vec<(f64, f64)> {
    v.sort_by(|a, b| a.0.total_cmp(&b.0));
    let mut out: Vec<(f64, f64)> = Vec::with_capacity(v.len());
    for (t, a) in v {
        match out.last_mut() {
            Some(last) if (t - last.0).abs() < MERGE_EPS => last.1 += a,
            _ => out.push((t, a)),
        }
    }
    out
}

/// Insensitivity band of `shaper` on an undamped mode: the contiguous interval of
/// normalised frequencies `r = ω/omega_design` around `r = 1` where `V(r·omega_design, 0)
/// ≤ v_tol`. Returns `(lo, hi)` as ratios (multiply by `omega_design` for rad/s); the
/// insensitivity is `hi − lo`. See [`insensitivity_band_damped`] for a damped mode.
pub fn insensitivity_band(shaper: &Shaper, omega_design: f64, v_tol: f64) -> (f64, f64) {
    insensitivity_band_damped(shaper, omega_design, 0.0, v_tol)
}

/// As [`insensitivity_band`], on modes of damping ratio `zeta`.
///
/// Scans `r` outward from 1 in steps of 1e-4 and refines each edge by bisection to 1e-10.
/// `V ≤ v_tol` is tested with an absolute slack of 1e-9 so that the EI humps, which touch
/// `v_tol` exactly, do not split the band on round-off. Returns `(1, 1)` if `V(1) > v_tol`;
/// the scan stops at `r = 0` and `r = 100` (an edge reported as 0 or 100 means "not found").
pub fn insensitivity_band_damped(
    shaper: &Shaper,
    omega_design: f64,
    zeta: f64,
    v_tol: f64,
) -> (f64, f64) {
    const STEP: f64 = 1e-4;
    const TOL: f64 = 1e-10;
    const SLACK: f64 = 1e-9;
    const R_MAX: f64 = 100.0;
    let ok = |r: f64| shaper.residual(r * omega_design, zeta) <= v_tol + SLACK;
    if !ok(1.0) {
        return (1.0, 1.0);
    }
    // Edge search in direction `dir`, returns the boundary ratio.
    let edge = |dir: f64, limit: f64| -> f64 {
        let mut k: u64 = 1;
        let mut good = 1.0;
        loop {
            let r = 1.0 + dir * k as f64 * STEP;
            if (dir < 0.0 && r <= limit) || (dir > 0.0 && r >= limit) {
                return limit;
            }
            if !ok(r) {
                // Bisection between `good` (ok) and `r` (not ok).
                let (mut a, mut b) = (good, r);
                while (b - a).abs() > TOL {
                    let m = 0.5 * (a + b);
                    if ok(m) {
                        a = m;
                    } else {
                        b = m;
                    }
                }
                return 0.5 * (a + b);
            }
            good = r;
            k += 1;
        }
    };
    (edge(-1.0, 0.0), edge(1.0, R_MAX))
}

#[cfg(test)]
mod tests {
    use super::*;

    const W: f64 = 2.0; // design frequency (rad/s), arbitrary
    const VT: f64 = 0.05;

    fn sum(s: &Shaper) -> f64 {
        s.amplitudes.iter().sum()
    }

    /// (kind, published lo, published hi, published width)
    const PUBLISHED: [(ShaperKind, f64, f64, f64); 7] = [
        (ShaperKind::Zv, 0.968, 1.032, 0.064),
        (ShaperKind::Mzv, 0.951, 1.055, 0.104),
        (ShaperKind::Zvd, 0.856, 1.144, 0.287),
        (ShaperKind::Ei, 0.800, 1.200, 0.399),
        (ShaperKind::Zvdd, 0.760, 1.240, 0.480),
        (ShaperKind::TwoHumpEi, 0.638, 1.362, 0.725),
        (ShaperKind::ThreeHumpEi, 0.518, 1.482, 0.964),
    ];

    #[test]
    fn published_five_percent_bands() {
        for (kind, lo_p, hi_p, w_p) in PUBLISHED {
            let s = Shaper::design(kind, W, 0.0, VT);
            let (lo, hi) = insensitivity_band(&s, W, VT);
            eprintln!(
                "{:9} band {lo:.4}–{hi:.4} (I = {:.4}) published {lo_p:.3}–{hi_p:.3} ({w_p:.3}), \
                 duration {:.4} T",
                kind.name(),
                hi - lo,
                s.duration() * W / (2.0 * PI)
            );
            assert!((lo - lo_p).abs() <= 0.005, "{kind:?} lo {lo}");
            assert!((hi - hi_p).abs() <= 0.005, "{kind:?} hi {hi}");
            assert!((hi - lo - w_p).abs() <= 0.005, "{kind:?} width {}", hi - lo);
        }
    }

    #[test]
    fn durations_in_periods() {
        let per = |k| Shaper::design(k, W, 0.0, VT).duration() * W / (2.0 * PI);
        for (k, d) in [
            (ShaperKind::Zv, 0.5),
            (ShaperKind::Mzv, 0.75),
            (ShaperKind::Zvd, 1.0),
            (ShaperKind::Ei, 1.0),
            (ShaperKind::Zvdd, 1.5),
            (ShaperKind::TwoHumpEi, 1.5),
            (ShaperKind::ThreeHumpEi, 2.0),
        ] {
            assert!((per(k) - d).abs() < 1e-12, "{k:?}");
        }
    }

    #[test]
    fn amplitudes_sum_to_one_and_times_ascend() {
        for kind in ShaperKind::ALL {
            for zeta in [0.0, 0.05, 0.3] {
                let s = Shaper::design(kind, W, zeta, VT);
                assert!((sum(&s) - 1.0).abs() < 1e-12, "{kind:?} ζ={zeta}");
                assert_eq!(s.times[0], 0.0);
                assert!(s.times.windows(2).all(|w| w[1] > w[0]));
                assert!(s.amplitudes.iter().all(|&a| a > 0.0));
            }
        }
    }

    #[test]
    fn known_amplitudes() {
        let s = Shaper::design(ShaperKind::ThreeHumpEi, W, 0.0, VT);
        // Singhose: ≈ [0.1125, 0.2375, 0.3000, 0.2375, 0.1125] for V = 5 %.
        for (a, e) in s
            .amplitudes
            .iter()
            .zip([0.1125, 0.2375, 0.3, 0.2375, 0.1125])
        {
            assert!((a - e).abs() < 5e-4, "{:?}", s.amplitudes);
        }
        let s = Shaper::design(ShaperKind::TwoHumpEi, W, 0.0, VT);
        for (a, e) in s.amplitudes.iter().zip([0.16, 0.34, 0.34, 0.16]) {
            assert!((a - e).abs() < 2e-3, "{:?}", s.amplitudes);
        }
    }

    #[test]
    fn zero_vibration_at_design() {
        for kind in [
            ShaperKind::Zv,
            ShaperKind::Mzv,
            ShaperKind::Zvd,
            ShaperKind::Zvdd,
        ] {
            for zeta in [0.0, 0.02, 0.1, 0.5] {
                let s = Shaper::design(kind, W, zeta, VT);
                let v = s.residual(W, zeta);
                assert!(v <= 1e-12, "{kind:?} ζ={zeta}: V={v}");
            }
        }
    }

    #[test]
    fn ei_vibration_at_design_is_v_tol() {
        for kind in [ShaperKind::Ei, ShaperKind::ThreeHumpEi] {
            for vt in [0.01, 0.05, 0.1] {
                let s = Shaper::design(kind, W, 0.0, vt);
                assert!((s.residual(W, 0.0) - vt).abs() < 1e-12, "{kind:?}");
            }
        }
        // Two-hump EI: zero at the design frequency, humps of height v_tol on both sides.
        let s = Shaper::design(ShaperKind::TwoHumpEi, W, 0.0, VT);
        assert!(s.residual(W, 0.0) < 1e-12);
        let vmax = (0..=4000)
            .map(|i| s.residual(W * (0.7 + 0.6 * i as f64 / 4000.0), 0.0))
            .fold(0.0, f64::max);
        assert!((vmax - VT).abs() < 1e-6, "hump {vmax}");
        // Damped EI family (exact design): V(ω_m) = v_tol on the damped mode, where the old
        // K-weighted amplitudes left 3.55 % (EI) and 2.49 % (three-hump) at ζ = 0.1.
        for kind in [ShaperKind::Ei, ShaperKind::ThreeHumpEi] {
            let s = Shaper::design(kind, W, 0.1, VT);
            let v = s.residual(W, 0.1);
            assert!((v - VT).abs() < 1e-12, "{kind:?} damped V={v}");
            assert!((sum(&s) - 1.0).abs() < 1e-14);
        }
        // The EI of the notes: A ≈ (0.3547, 0.4534, 0.1919), t₂ ≈ 0.5047 T_d, at ζ = 0.1.
        let s = Shaper::design(ShaperKind::Ei, W, 0.1, VT);
        let t_d = 2.0 * PI / (W * (1.0f64 - 0.01).sqrt());
        for (a, e) in s.amplitudes.iter().zip([0.3547, 0.4534, 0.1919]) {
            assert!((a - e).abs() < 1e-4, "{:?}", s.amplitudes);
        }
        assert!((s.times[1] / t_d - 0.5047).abs() < 1e-4 && (s.times[2] - t_d).abs() < 1e-12);
        let s = Shaper::design(ShaperKind::TwoHumpEi, W, 0.1, VT);
        assert!(s.residual(W, 0.1) < 1e-12);
        let (lo, hi) = insensitivity_band_damped(&s, W, 0.1, VT);
        assert!(lo < 0.7 && hi > 1.3, "damped 2-hump band {lo}–{hi}");
        // Beyond the range: refused, not approximated.
        for kind in [
            ShaperKind::Ei,
            ShaperKind::TwoHumpEi,
            ShaperKind::ThreeHumpEi,
        ] {
            let top = kind.max_damping_ratio().unwrap();
            assert!(Shaper::try_design(kind, W, top, VT).is_ok());
        }
        assert!(Shaper::try_design(ShaperKind::ThreeHumpEi, W, 0.4, VT).is_err());
    }

    #[test]
    fn damped_zv_is_exact_on_damped_mode() {
        let (w, z) = (3.7, 0.2);
        let s = Shaper::design(ShaperKind::Zv, w, z, VT);
        let k = (-z * PI / (1.0 - z * z).sqrt()).exp();
        assert!((s.amplitudes[0] - 1.0 / (1.0 + k)).abs() < 1e-15);
        assert!((s.times[1] - PI / (w * (1.0 - z * z).sqrt())).abs() < 1e-15);
        assert!(s.residual(w, z) < 1e-12);
        // ... but not on the undamped mode of the same ω.
        assert!(s.residual(w, 0.0) > 1e-3);
    }

    #[test]
    fn convolution_cancels_both_modes() {
        let (w1, w2) = (1.3, 4.1);
        let a = Shaper::design(ShaperKind::Zv, w1, 0.0, VT);
        let b = Shaper::design(ShaperKind::Zv, w2, 0.0, VT);
        let c = a.convolve(&b);
        assert_eq!(c.amplitudes.len(), 4);
        assert!((sum(&c) - 1.0).abs() < 1e-15);
        assert!((c.duration() - a.duration() - b.duration()).abs() < 1e-12);
        assert!(c.residual(w1, 0.0) < 1e-12);
        assert!(c.residual(w2, 0.0) < 1e-12);
        // Self-convolution of ZV = ZVD (merging the two middle impulses).
        let zz = a.convolve(&a);
        let zvd = Shaper::design(ShaperKind::Zvd, w1, 0.0, VT);
        assert_eq!(zz.amplitudes.len(), 3);
        for i in 0..3 {
            assert!((zz.amplitudes[i] - zvd.amplitudes[i]).abs() < 1e-15);
            assert!((zz.times[i] - zvd.times[i]).abs() < 1e-12);
        }
    }

    #[test]
    fn shape_unit_step_gives_impulses() {
        for kind in ShaperKind::ALL {
            let s = Shaper::design(kind, W, 0.05, VT);
            let out = s.shape_steps(&[(0.0, 1.0)]);
            let expect: Vec<(f64, f64)> = s
                .times
                .iter()
                .copied()
                .zip(s.amplitudes.iter().copied())
                .collect();
            assert_eq!(out, expect);
        }
    }

    #[test]
    fn shape_bang_coast_bang() {
        let (a, t1, tc) = (0.5, 2.0, 1.0);
        let steps = [(0.0, a), (t1, -a), (t1 + tc, -a), (2.0 * t1 + tc, a)];
        let s = Shaper::design(ShaperKind::Zv, W, 0.0, VT);
        let out = s.shape_steps(&steps);
        assert_eq!(out.len(), 8);
        assert!(out.windows(2).all(|w| w[1].0 >= w[0].0));
        // Net jump 0, same net "area": Σ jump·time unchanged up to the shaper centroid shift.
        let net: f64 = out.iter().map(|p| p.1).sum();
        assert!(net.abs() < 1e-15);
        // Coast-free case: −a at t1 twice merges into one step of −2a·A_j.
        let steps = [(0.0, a), (t1, -a), (t1, -a), (2.0 * t1, a)];
        let out = s.shape_steps(&steps);
        assert_eq!(out.len(), 6);
        assert!((out[2].1 + 2.0 * a * s.amplitudes[0]).abs() < 1e-15);
    }

    #[test]
    fn parse_name_roundtrip() {
        for k in ShaperKind::ALL {
            assert_eq!(ShaperKind::parse(k.name()), Some(k));
        }
        assert_eq!(ShaperKind::parse("ZV"), None);
        assert_eq!(ShaperKind::parse("4hump_ei"), None);
    }

    #[test]
    fn band_degenerate() {
        // Shaper designed for another mode: V(1) > v_tol → (1, 1).
        let s = Shaper::design(ShaperKind::Zv, 2.0 * W, 0.0, VT);
        assert_eq!(insensitivity_band(&s, W, VT), (1.0, 1.0));
        // Damped band on the damped design mode contains 1.
        let s = Shaper::design(ShaperKind::Zvd, W, 0.1, VT);
        let (lo, hi) = insensitivity_band_damped(&s, W, 0.1, VT);
        assert!(lo < 1.0 && hi > 1.0 && hi - lo > 0.2);
    }
}
