//! Eq. 25 and the envelope amplitude, and the metrics of a simulated manoeuvre.

use super::{Amplitude, Trajectory};
use crate::plant::Plant;

impl Amplitude {
    /// The vibration amplitude of the state x = [Θ; Θ̇].
    ///
    /// ```
    /// use psc::internals::{plant::Plant, problem::PlantSpec, sim::Amplitude};
    /// let plant = Plant::from_spec(&PlantSpec::Modal {
    ///     frequencies: vec![2.0], damping_ratios: None, participation: None });
    /// // ψ = 0.3, ψ̇ = 0.8: sqrt(0.3² + (0.8/2)²) = 0.5 either way on an undamped mode.
    /// assert!((Amplitude::Eq25.measure(&plant, &[0.3, 0.8]) - 0.5).abs() < 1e-15);
    /// assert_eq!(Amplitude::Envelope.measure(&plant, &[0.3, 0.8]), Amplitude::Eq25.measure(&plant, &[0.3, 0.8]));
    /// ```
    pub fn measure(self, plant: &Plant, x: &[f64]) -> f64 {
        let n = plant.coordinates();
        let w = plant.vib_frequencies();
        let weights = plant.vib_weights();
        match self {
            Amplitude::Eq25 => (0..n)
                .map(|k| weights[k] * (x[k] * x[k] + (x[n + k] / w[k]).powi(2)).sqrt())
                .sum(),
            Amplitude::Envelope => {
                let zeta = plant.vib_damping_ratios();
                (0..n)
                    .map(|k| {
                        let wd = w[k] * (1.0 - zeta[k] * zeta[k]).sqrt();
                        let v = (x[n + k] + zeta[k] * w[k] * x[k]) / wd;
                        weights[k] * (x[k] * x[k] + v * v).sqrt()
                    })
                    .sum()
            }
        }
    }

    /// The name in problem files (`amplitude`).
    pub fn name(self) -> &'static str {
        match self {
            Amplitude::Eq25 => "eq25",
            Amplitude::Envelope => "envelope",
        }
    }
}

/// Residual vibration amplitude at the end of the manoeuvre (Eq. 25):
/// Σ_k w_k sqrt(x_k² + (ẋ_k/ω_n,k)²), with w = 1 for θ and 1/h for each q_i of a tank.
pub fn vib_amp(plant: &Plant, x: &[f64]) -> f64 {
    Amplitude::Eq25.measure(plant, x)
}

/// Metrics of one simulated manoeuvre.
#[derive(Debug, Clone, PartialEq)]
pub struct Metrics {
    /// Q: root mean square of Σ q_i over the dt samples on [0, T] (mm); tanks only.
    pub q_rms_mm: Option<f64>,
    /// Peak |Σ q_i| over the samples (mm): surface motion at the wall; tanks only.
    pub peak_surface_mm: Option<f64>,
    /// Peak |θ| over the samples (rad); plants with a swing angle (tanks, pendulums).
    pub peak_swing: Option<f64>,
    /// Eq. 25 at T.
    pub vib_amp: f64,
    /// Largest |state| at T.
    pub residual_state: f64,
}

/// Metrics of a simulated manoeuvre, Vib.Amp by Eq. 25.
pub fn metrics(plant: &Plant, traj: &Trajectory) -> Metrics {
    metrics_with(plant, traj, Amplitude::Eq25)
}

/// [`metrics`] with Vib.Amp measured by `amplitude`.
pub(crate) fn metrics_with(plant: &Plant, traj: &Trajectory, amplitude: Amplitude) -> Metrics {
    let vib = amplitude.measure(plant, &traj.final_state);
    let residual_state = crate::numeric::max_abs(&traj.final_state);
    let peak_swing = plant
        .swing_coordinate()
        .map(|k| traj.states.iter().fold(0.0f64, |a, x| a.max(x[k].abs())));
    match plant.sloshing_modes() {
        Some(n) => {
            let surf: Vec<f64> = traj
                .states
                .iter()
                .map(|x| x[1..=n].iter().sum::<f64>())
                .collect();
            let q = (surf.iter().map(|s| s * s).sum::<f64>() / surf.len() as f64).sqrt();
            let peak = crate::numeric::max_abs(&surf);
            Metrics {
                q_rms_mm: Some(q * 1e3),
                peak_surface_mm: Some(peak * 1e3),
                peak_swing,
                vib_amp: vib,
                residual_state,
            }
        }
        None => Metrics {
            q_rms_mm: None,
            peak_surface_mm: None,
            peak_swing,
            vib_amp: vib,
            residual_state,
        },
    }
}
