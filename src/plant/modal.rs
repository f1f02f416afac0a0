//! The `modal` plant: decoupled modes ψ̈_k + 2ζ_k ω_k ψ̇_k + ω_k² ψ_k = p_k ü given by their
//! frequencies, damping ratios and participation factors.

use super::{LinearModel, Plant, PlantKey, PlantKind, UndampedModes};
use nalgebra::{DMatrix, DVector};

/// Decoupled modal data and its diagonal linear model.
#[derive(Debug, Clone)]
pub struct ModalPlant {
    /// ω of each mode (rad/s), in the spec's order.
    pub frequencies: Vec<f64>,
    /// ζ of each mode (zero where the spec gives none).
    pub damping_ratios: Vec<f64>,
    /// The diagonal model: M = I, C = diag(2ζω), K = diag(ω²), B = p.
    pub linear: LinearModel,
}

impl ModalPlant {
    /// The plant of `frequencies` with `damping_ratios` (default zero) and `participation`
    /// (default one).
    pub fn new(
        frequencies: &[f64],
        damping_ratios: Option<&[f64]>,
        participation: Option<&[f64]>,
    ) -> ModalPlant {
        let n = frequencies.len();
        let z = |i: usize| damping_ratios.map_or(0.0, |d| d[i]);
        let p = |i: usize| participation.map_or(1.0, |p| p[i]);
        ModalPlant {
            frequencies: frequencies.to_vec(),
            damping_ratios: (0..n).map(z).collect(),
            linear: LinearModel {
                m: DMatrix::identity(n, n),
                c: DMatrix::from_fn(n, n, |i, j| {
                    if i == j {
                        2.0 * z(i) * frequencies[i]
                    } else {
                        0.0
                    }
                }),
                k: DMatrix::from_fn(
                    n,
                    n,
                    |i, j| {
                        if i == j { frequencies[i].powi(2) } else { 0.0 }
                    },
                ),
                b: DVector::from_fn(n, |i, _| p(i)),
            },
        }
    }
}

impl PlantKind for ModalPlant {
    fn kind(&self) -> &'static str {
        "modal"
    }

    fn linear(&self) -> &LinearModel {
        &self.linear
    }

    /// The modes as given, in their own order (Φ = I, p = B).
    fn undamped_modes(&self) -> UndampedModes {
        let n = self.frequencies.len();
        UndampedModes {
            omega: self.frequencies.clone(),
            shapes: DMatrix::identity(n, n),
            participation: self.linear.b.iter().copied().collect(),
        }
    }

    /// Each mode's own ω.
    fn vib_frequencies(&self) -> Vec<f64> {
        self.frequencies.clone()
    }

    /// C_kk / (2 ω_k) of each mode.
    fn vib_damping_ratios(&self) -> Vec<f64> {
        (0..self.frequencies.len())
            .map(|k| self.linear.c[(k, k)] / (2.0 * self.frequencies[k]))
            .collect()
    }

    /// ω → s ω and C → s C: still a modal plant.
    fn with_frequency_scale(&self, s: f64) -> Plant {
        ModalPlant {
            frequencies: self.frequencies.iter().map(|w| w * s).collect(),
            damping_ratios: self.damping_ratios.clone(),
            linear: self.linear.scaled(s),
        }
        .into()
    }

    /// C_kk = 2 ζ ω_k on every mode.
    fn with_damping_ratio(&self, zeta: f64) -> Plant {
        let mut c = self.linear.c.clone();
        for (k, w) in self.frequencies.iter().enumerate() {
            c[(k, k)] = 2.0 * zeta * w;
        }
        ModalPlant {
            frequencies: self.frequencies.clone(),
            damping_ratios: vec![zeta; self.frequencies.len()],
            linear: LinearModel {
                c,
                ..self.linear.clone()
            },
        }
        .into()
    }

    fn key(&self) -> PlantKey {
        let mut values = self.frequencies.clone();
        values.extend(self.linear.key_values());
        PlantKey {
            kind: self.kind(),
            values,
        }
    }

    /// `damping_ratios[k]` (zero where the spec gives none).
    fn shaper_damping(&self, k: usize) -> Option<(f64, String)> {
        Some((self.damping_ratios[k], format!("plant.damping_ratios[{k}]")))
    }

    fn stiffness_path(&self) -> &'static str {
        "plant.frequencies"
    }

    fn excitation_path(&self) -> &'static str {
        "plant.participation"
    }
}
