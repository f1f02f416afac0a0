//! The `matrices` plant: a linear model M Θ̈ + C Θ̇ + K Θ = B ü given by its matrices (Eq. 1),
//! with no nonlinear model and no physical parameters.

use super::{KindSummary, LinearModel, PlantKey, PlantKind};
use nalgebra::{DMatrix, DVector};

/// The model of a `matrices` spec's fields (row-major, C default zero).
pub(super) fn from_spec(
    m: &[Vec<f64>],
    c: Option<&[Vec<f64>]>,
    k: &[Vec<f64>],
    b: &[f64],
) -> LinearModel {
    let n = b.len();
    let mat = |rows: &[Vec<f64>]| DMatrix::from_fn(n, n, |i, j| rows[i][j]);
    LinearModel {
        m: mat(m),
        c: c.map(mat).unwrap_or_else(|| DMatrix::zeros(n, n)),
        k: mat(k),
        b: DVector::from_column_slice(b),
    }
}

impl PlantKind for LinearModel {
    fn kind(&self) -> &'static str {
        "matrices"
    }

    fn linear(&self) -> &LinearModel {
        self
    }

    /// The coordinate's own C_kk / (2 sqrt(K_kk M_kk)), capped below 1.
    fn vib_damping_ratios(&self) -> Vec<f64> {
        (0..self.coordinates())
            .map(|k| {
                (self.c[(k, k)] / (2.0 * (self.k[(k, k)] * self.m[(k, k)]).sqrt()))
                    .clamp(0.0, 0.999)
            })
            .collect()
    }

    fn key(&self) -> PlantKey {
        PlantKey {
            kind: self.kind(),
            values: self.key_values(),
        }
    }

    fn summary(&self) -> KindSummary {
        KindSummary::default()
    }

    fn stiffness_path(&self) -> &'static str {
        "plant.K"
    }

    fn excitation_path(&self) -> &'static str {
        "plant.B"
    }
}
