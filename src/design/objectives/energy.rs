//! Energy objective: the gentlest command, minimum ∫ü² or ∫(dü/dt)², through its Gram matrix.

use super::{DesignContext, Program, Staged, add_gram};
use crate::command::basis;
use nalgebra::{DMatrix, DVector};

/// Minimise ∫₀^τ ü² dt (m²/s³) or ∫₀^τ (dü/dt)² dt (m²/s⁵): the gentlest command that meets the rows.
///
/// Cost: the Gram matrix is a diagonal for ∫ü² (O((m+1)²) to fill) and O((m+1)³) for the
/// jerk (m + 1 Gauss nodes); one QP in the free coefficients; the plant (N) enters only
/// through the exact rows.
pub struct Energy {
    /// ∫(d³u/dt³)² (jerk) instead of ∫ü².
    pub jerk: bool,
}

/// ∫ü², the remaining freedom of the objectives whose own terms are rows or cones.
pub(super) const ACCELERATION_ENERGY: Energy = Energy { jerk: false };

impl Energy {
    /// Gram matrix G with ∫ (measure)² dt = cᵀ G c.
    pub(crate) fn gram(&self, ctx: &DesignContext) -> DMatrix<f64> {
        let m = ctx.degree;
        if !self.jerk {
            let d = basis::gram_diagonal(m);
            return DMatrix::from_fn(
                m + 1,
                m + 1,
                |i, j| if i == j { ctx.tau * d[i] } else { 0.0 },
            );
        }
        // ∫₀^τ (dü/dt)² dt = (1/τ) ∫₀¹ (Σ c_j P̃_j'(s))² ds, exact with m + 1 Gauss nodes.
        let (x, w) = basis::gauss_legendre01(m + 1);
        let mut g = DMatrix::zeros(m + 1, m + 1);
        for (xk, wk) in x.iter().zip(&w) {
            let d = basis::derivatives(*xk, m);
            for i in 0..=m {
                for j in 0..=m {
                    g[(i, j)] += wk * d[i] * d[j] / ctx.tau;
                }
            }
        }
        g
    }

    /// Adds the (scaled) Gram matrix to the program's objective.
    pub(super) fn add_to(&self, ctx: &DesignContext, prog: &mut Program) {
        add_gram(prog, &self.gram(ctx));
    }
}

impl Staged for Energy {
    /// The Gram matrix G.
    type Data = DMatrix<f64>;
    fn name(&self) -> String {
        if self.jerk {
            "energy (integral of jerk squared)".into()
        } else {
            "energy (integral of acceleration squared)".into()
        }
    }
    fn prepare(&self, ctx: &DesignContext) -> Result<DMatrix<f64>, String> {
        Ok(self.gram(ctx))
    }
    fn build_with(
        &self,
        _ctx: &DesignContext,
        g: &DMatrix<f64>,
        prog: &mut Program,
    ) -> Result<(), String> {
        add_gram(prog, g);
        Ok(())
    }
    fn measure_with(&self, _ctx: &DesignContext, g: &DMatrix<f64>, c: &[f64]) -> f64 {
        let cv = DVector::from_column_slice(c);
        (cv.transpose() * g * &cv)[0]
    }
}
