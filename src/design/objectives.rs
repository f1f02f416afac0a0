//! Objectives: what the free coefficients are spent on. Each adds variables, rows, cones and
//! quadratic terms to the same program; the exact rows and |ü| ≤ a_max are added by the caller.

use super::DesignContext;
use super::program::Program;
use crate::command::basis;
use crate::problem::ObjectiveSpec;
use nalgebra::{DMatrix, DVector};

pub trait Objective: Sync {
    /// Name written into results, e.g. `"energy"`.
    fn name(&self) -> String;
    /// Adds the objective's terms to the program (variables 0..=m are the coefficients c).
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String>;
    /// Equality rows beyond the exact PSC rows (e.g. zero-derivative rows).
    fn extra_equalities(&self, _ctx: &DesignContext) -> Option<(DMatrix<f64>, DVector<f64>)> {
        None
    }
    /// The measure the objective minimises, evaluated on a coefficient vector (SI units).
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64;
    /// Appended to the reason when the program is infeasible: which of the objective's own
    /// rows or cones made it so (None: the objective adds no hard constraint).
    fn infeasible_hint(&self, _ctx: &DesignContext) -> Option<String> {
        None
    }
}

/// Minimise ∫₀^τ ü² dt (m²/s³) or ∫₀^τ (dü/dt)² dt (m²/s⁵): the gentlest command that meets the rows.
pub struct Energy {
    pub jerk: bool,
}

impl Energy {
    /// Gram matrix G with ∫ (measure)² dt = cᵀ G c.
    fn gram(&self, ctx: &DesignContext) -> DMatrix<f64> {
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
}

impl Objective for Energy {
    fn name(&self) -> String {
        if self.jerk {
            "energy (integral of jerk squared)".into()
        } else {
            "energy (integral of acceleration squared)".into()
        }
    }
    fn build(&self, ctx: &DesignContext, prog: &mut Program) -> Result<(), String> {
        let g = self.gram(ctx);
        let scale = 1.0 / g.amax();
        for i in 0..=ctx.degree {
            for j in i..=ctx.degree {
                let v = 2.0 * g[(i, j)] * scale;
                if v != 0.0 {
                    prog.add_quadratic(i, j, v);
                }
            }
        }
        Ok(())
    }
    fn measure(&self, ctx: &DesignContext, c: &[f64]) -> f64 {
        let g = self.gram(ctx);
        let cv = DVector::from_column_slice(c);
        (cv.transpose() * g * &cv)[0]
    }
}

/// The objective a design spec asks for; none means ∫ü² (only used when there are free degrees).
pub fn objective_from_spec(spec: Option<&ObjectiveSpec>) -> Box<dyn Objective> {
    match spec {
        None => Box::new(Energy { jerk: false }),
        Some(ObjectiveSpec::Energy { measure }) => Box::new(Energy {
            jerk: measure.as_deref() == Some("jerk"),
        }),
        Some(_) => Box::new(Energy { jerk: false }),
    }
}
