//! Monte Carlo robustness (`robustness.monte_carlo`): random plants drawn around nominal, and
//! the statistics of each command's Vib% of TORB over them.
//!
//! **Draws.** Sample `i` uses its own generator, ChaCha8 seeded with `seed_from_u64(seed)` on
//! stream `i` (`set_stream`), so its numbers depend on (seed, i) only: sample 7 is the same
//! whether 10 or 2000 samples are drawn, on every platform and thread count (ChaCha's output is
//! fixed by its specification; `Cargo.lock` pins `rand_distr`'s normal algorithm). In that
//! stream the configured quantities are drawn in a fixed order: depth, cable length, damping
//! ratio, the hoist's end (last, so that adding it left the other draws as they were). A `{"normal": σ}` factor is σ·z with z standard normal, redrawn (in the same stream)
//! until |z| ≤ 3: truncated at ±3σ. A `{"uniform": w}` factor is w·(2u − 1), u uniform on
//! [0, 1); a damping range `{"uniform": [a, b]}` gives a + (b − a)·u.
//!
//! **Statistics.** `within_tolerance` is the fraction of samples with Vib% ≤ tolerance_pct (up
//! to tol·(1 + 1e-6), as the sweeps' bands count), with its Wilson score 95 % interval
//! ([`wilson`]); p50 and p95 are [`quantile`]s (linear interpolation between order statistics,
//! Hyndman–Fan type 7).

use super::UnitValue;
use crate::plant::{Factors, Plant};
use crate::problem::{MonteCarloSpec, RatioSpread, Spread};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use serde::Serialize;

/// The 0.975 quantile of the standard normal: the z of a two-sided 95 % interval.
pub const Z95: f64 = 1.959963984540054;

/// A normal factor is redrawn until |z| ≤ this (truncation at ±3σ).
pub const TRUNCATION_SD: f64 = 3.0;

/// One random plant: relative factors of depth and cable length (0 where not drawn) and the
/// damping ratio (None: the simulation plant's own).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sample {
    /// Depth = nominal × (1 + depth_factor).
    pub depth_factor: f64,
    /// Cable length = nominal × (1 + cable_factor).
    pub cable_factor: f64,
    /// The liquid's (tank) or every mode's (modal) damping ratio; None: the plant's own.
    pub damping_ratio: Option<f64>,
    /// The hoist's change of length × (1 + factor) (`Factors::hoist_end`); None: not drawn.
    pub hoist_end_factor: Option<f64>,
}

fn spread(rng: &mut ChaCha8Rng, s: Spread) -> f64 {
    match s {
        Spread::Normal(sd) => loop {
            let z: f64 = StandardNormal.sample(rng);
            if z.abs() <= TRUNCATION_SD {
                break sd * z;
            }
        },
        Spread::Uniform(w) => w * (2.0 * rng.random::<f64>() - 1.0),
    }
}

/// Sample `index` of `spec`: a function of (seed, index) only.
pub fn draw(spec: &MonteCarloSpec, index: usize) -> Sample {
    let mut rng = ChaCha8Rng::seed_from_u64(spec.seed);
    rng.set_stream(index as u64);
    let depth_factor = spec.depth.map_or(0.0, |s| spread(&mut rng, s));
    let cable_factor = spec.cable_length.map_or(0.0, |s| spread(&mut rng, s));
    let damping_ratio = spec.damping_ratio.map(|RatioSpread::Uniform([a, b])| {
        let u: f64 = rng.random();
        a + (b - a) * u
    });
    let hoist_end_factor = spec.hoist_end.map(|s| spread(&mut rng, s));
    Sample {
        depth_factor,
        cable_factor,
        damping_ratio,
        hoist_end_factor,
    }
}

/// Every sample of `spec`, in index order.
pub fn samples(spec: &MonteCarloSpec) -> Vec<Sample> {
    (0..spec.samples).map(|i| draw(spec, i)).collect()
}

/// The plant of one sample, built on `base` (the simulation plant): its depth, cable length
/// and hoist's end changed by the sample's factors where the kind has them, then every mode's damping
/// ratio set to the sample's ([`Plant::with_damping_ratio`]; validation refuses a damping
/// spread on a plant without one).
pub fn sample_plant(base: &Plant, s: &Sample) -> Plant {
    let p = base.with_factors(Factors {
        depth: s.depth_factor,
        cable_length: s.cable_factor,
        hoist_end: s.hoist_end_factor.unwrap_or(0.0),
    });
    match s.damping_ratio {
        Some(z) => p.with_damping_ratio(z),
        None => p,
    }
}

/// The Wilson score interval of a binomial proportion k/n at z = [`Z95`]:
/// (p̂ + z²/2n ± z sqrt(p̂(1 − p̂)/n + z²/4n²)) / (1 + z²/n).
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let (k, n, z2) = (k as f64, n as f64, Z95 * Z95);
    let p = k / n;
    let denom = 1.0 + z2 / n;
    let centre = (p + z2 / (2.0 * n)) / denom;
    let half = Z95 * (p * (1.0 - p) / n + z2 / (4.0 * n * n)).sqrt() / denom;
    // Exactly 0 (k = 0) and 1 (k = n), where rounding would leave ±1e-17.
    let lo = if k == 0.0 { 0.0 } else { centre - half };
    let hi = if k == n { 1.0 } else { centre + half };
    [lo, hi]
}

/// The p-quantile of ascending `sorted` (non-empty) by linear interpolation between order
/// statistics (Hyndman–Fan type 7, R's and NumPy's default): h = (n − 1) p,
/// x[⌊h⌋] + (h − ⌊h⌋)(x[⌊h⌋ + 1] − x[⌊h⌋]).
pub fn quantile(sorted: &[f64], p: f64) -> f64 {
    let h = (sorted.len() - 1) as f64 * p;
    let lo = h.floor() as usize;
    let hi = (lo + 1).min(sorted.len() - 1);
    sorted[lo] + (h - lo as f64) * (sorted[hi] - sorted[lo])
}

/// The Monte Carlo report of one command.
#[derive(Debug, Clone, Serialize)]
pub struct MonteCarloOut {
    /// Number of random plants.
    pub samples: usize,
    /// The seed every sample's random numbers derive from (with its index).
    pub seed: u64,
    /// Fraction of samples with Vib% ≤ tolerance_pct.
    pub within_tolerance: f64,
    /// Wilson score 95 % interval of `within_tolerance`.
    pub within_tolerance_ci95: [f64; 2],
    /// Mean of Vib% of TORB.
    pub mean: f64,
    /// Median (type 7).
    pub p50: f64,
    /// 95th percentile (type 7).
    pub p95: f64,
    /// Maximum.
    pub max: f64,
    /// Samples whose Vib% is relative to the step amplitude (TORB leaves no residual there).
    #[serde(skip_serializing_if = "is_zero")]
    pub step_reference_samples: usize,
    /// Vib% of every sample, in index order (the CSV and the figure; not in the JSON).
    #[serde(skip)]
    pub vib_pct: Vec<f64>,
}

fn is_zero(n: &usize) -> bool {
    *n == 0
}

/// The statistics of one command's sample values.
pub(crate) fn summarize(seed: u64, tolerance_pct: f64, values: &[UnitValue]) -> MonteCarloOut {
    let n = values.len();
    let vib_pct: Vec<f64> = values.iter().map(|v| v.vib_pct).collect();
    let mut sorted = vib_pct.clone();
    sorted.sort_by(f64::total_cmp);
    let tol_in = tolerance_pct * (1.0 + 1e-6);
    let k = vib_pct.iter().filter(|&&v| v <= tol_in).count();
    MonteCarloOut {
        samples: n,
        seed,
        within_tolerance: k as f64 / n as f64,
        within_tolerance_ci95: wilson(k, n),
        mean: vib_pct.iter().sum::<f64>() / n as f64,
        p50: quantile(&sorted, 0.5),
        p95: quantile(&sorted, 0.95),
        max: sorted[n - 1],
        step_reference_samples: values.iter().filter(|v| v.step).count(),
        vib_pct,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn spec(samples: usize) -> MonteCarloSpec {
        MonteCarloSpec {
            samples,
            seed: 7,
            depth: Some(Spread::Normal(0.1)),
            cable_length: Some(Spread::Uniform(0.2)),
            damping_ratio: Some(RatioSpread::Uniform([0.0, 0.02])),
            hoist_end: None,
        }
    }

    #[test]
    fn wilson_matches_hand_computed_values() {
        // k = 8, n = 10: p = 0.8, z² = 3.841459, denom = 1.3841459,
        // centre = (0.8 + 0.19207) / 1.3841459 = 0.716743,
        // half = 1.959964 · sqrt(0.016 + 0.0096037) / 1.3841459 = 0.226562.
        let [lo, hi] = wilson(8, 10);
        assert!((lo - 0.490162).abs() < 1e-5, "{lo}");
        assert!((hi - 0.943318).abs() < 1e-5, "{hi}");
        // k = 0: [0, z²/(n + z²)] = [0, 3.841459 / 103.841459].
        let [lo, hi] = wilson(0, 100);
        assert_eq!(lo, 0.0);
        assert!((hi - 0.0369935).abs() < 1e-6, "{hi}");
        // k = n mirrors k = 0.
        let [lo, hi] = wilson(100, 100);
        assert!((lo - (1.0 - 0.0369935)).abs() < 1e-6 && (hi - 1.0).abs() < 1e-15);
    }

    #[test]
    fn quantiles_interpolate_order_statistics() {
        let x = [1.0, 2.0, 4.0, 8.0, 16.0];
        assert_eq!(quantile(&x, 0.5), 4.0);
        // h = 4 · 0.95 = 3.8: 8 + 0.8 · 8.
        assert!((quantile(&x, 0.95) - 14.4).abs() < 1e-12);
        assert_eq!(quantile(&x, 0.0), 1.0);
        assert_eq!(quantile(&x, 1.0), 16.0);
        // h = 3 · 0.5 = 1.5: 2 + 0.5 · 2.
        assert_eq!(quantile(&[1.0, 2.0, 4.0, 8.0], 0.5), 3.0);
        assert_eq!(quantile(&[5.0], 0.95), 5.0);
    }

    #[test]
    fn summary_counts_the_tolerance_and_the_step_references() {
        let v = |vib_pct, step| UnitValue { vib_pct, step };
        let s = summarize(
            3,
            5.0,
            &[v(1.0, false), v(5.0, false), v(9.0, true), v(2.0, false)],
        );
        assert_eq!(s.within_tolerance, 0.75);
        assert_eq!(s.within_tolerance_ci95, wilson(3, 4));
        assert_eq!((s.mean, s.p50, s.max), (4.25, 3.5, 9.0));
        assert!((s.p95 - (5.0 + 0.85 * 4.0)).abs() < 1e-12);
        assert_eq!(s.step_reference_samples, 1);
    }

    #[test]
    fn a_sample_does_not_depend_on_the_count() {
        let short = samples(&spec(10));
        let long = samples(&spec(2000));
        assert_eq!(short[..], long[..10]);
        assert_eq!(draw(&spec(1), 1999), long[1999]);
        // Another seed gives other numbers; distinct samples differ.
        let other = MonteCarloSpec {
            seed: 8,
            ..spec(10)
        };
        assert_ne!(samples(&other)[0], short[0]);
        assert_ne!(short[0], short[1]);
    }

    #[test]
    fn draws_have_their_distributions() {
        let all = samples(&spec(100_000));
        let n = all.len() as f64;
        let moments = |x: &dyn Fn(&Sample) -> f64| {
            let m = all.iter().map(x).sum::<f64>() / n;
            let v = all.iter().map(|s| (x(s) - m).powi(2)).sum::<f64>() / (n - 1.0);
            (m, v.sqrt())
        };
        // Normal σ = 0.1 truncated at ±3σ: sd = 0.1 · sqrt(1 − 6 φ(3)/(2Φ(3) − 1)) = 0.098658.
        let (m, sd) = moments(&|s| s.depth_factor);
        assert!(m.abs() < 4.0 * 0.1 / n.sqrt(), "depth mean {m}");
        assert!((sd - 0.098658).abs() < 0.001, "depth sd {sd}");
        assert!(all.iter().all(|s| s.depth_factor.abs() <= 0.3));
        let beyond = |k: f64| {
            all.iter()
                .filter(|s| s.depth_factor.abs() > k * 0.1)
                .count()
        };
        // P(|z| > 2 | |z| ≤ 3) = (0.045500 − 0.002700)/0.997300 = 0.042916.
        let p2 = beyond(2.0) as f64 / n;
        assert!((p2 - 0.042916).abs() < 0.003, "tail {p2}");
        // Uniform on [−0.2, 0.2): mean 0, sd 0.2/√3.
        let (m, sd) = moments(&|s| s.cable_factor);
        assert!(
            m.abs() < 4.0 * 0.2 / 3f64.sqrt() / n.sqrt(),
            "cable mean {m}"
        );
        assert!((sd - 0.2 / 3f64.sqrt()).abs() < 0.001, "cable sd {sd}");
        assert!(all.iter().all(|s| (-0.2..0.2).contains(&s.cable_factor)));
        let (m, _) = moments(&|s| s.damping_ratio.unwrap());
        assert!((m - 0.01).abs() < 1e-4, "damping mean {m}");
        assert!(
            all.iter()
                .all(|s| (0.0..0.02).contains(&s.damping_ratio.unwrap()))
        );
    }
}
