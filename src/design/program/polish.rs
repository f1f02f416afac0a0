//! KKT polishing: clarabel's solution made exact on the active set its duals point at.

use super::clarabel::Conic;
use super::{ActiveSet, PIVOTS_PER_VARIABLE, POLISH_CHANGES, Reduced, TOL};
use nalgebra::DVector;

impl Reduced {
    /// clarabel's solution made exact: an LP on the simplex basis its duals support, a QP or
    /// norm-row program by Newton steps from the active set it holds. None where the KKT
    /// conditions cannot be verified (clarabel's point then stands).
    pub(super) fn polish(&self, conic: &Conic) -> Option<ActiveSet> {
        if self.is_lp() {
            self.lp_basis(
                self.basis_from_duals(&conic.y, &conic.z),
                PIVOTS_PER_VARIABLE * self.n,
            )
        } else {
            // clarabel's active set: every zero-cone row, and the rows and norm rows
            // it holds with equality (slack ≤ `clarabel_active` of the row scale); multipliers
            // from its duals.
            let rows: Vec<usize> = (0..self.rows.len())
                .filter(|&i| self.is_zero(i) || self.rel_slack(i, &conic.y) <= TOL.clarabel_active)
                .collect();
            let lambda = rows.iter().map(|&i| conic.z[i]).collect();
            let norms: Vec<usize> = (0..self.norm_rows.len())
                .filter(|&j| {
                    let nr = &self.norm_rows[j];
                    nr.value(&conic.y) >= -TOL.clarabel_active * nr.scale
                })
                .collect();
            let eta = norms.iter().map(|&j| conic.z[conic.sum_rows[j]]).collect();
            // A sum of norms is minimised group-sparse: terms clarabel leaves at
            // ~0 (below `apex` of the row's largest) are at their apex.
            let mut apex = Vec::new();
            for &j in &norms {
                let sizes: Vec<f64> = self.norm_rows[j]
                    .norms
                    .iter()
                    .map(|(u, w)| (w - u * &conic.y).norm())
                    .collect();
                let big = sizes.iter().fold(0.0f64, |m, v| m.max(*v));
                for (i, sz) in sizes.iter().enumerate() {
                    if *sz <= TOL.apex * big {
                        apex.push((j, i));
                    }
                }
            }
            let mu = apex
                .iter()
                .map(|&(j, i)| DVector::zeros(self.norm_rows[j].norms[i].0.nrows()))
                .collect();
            self.newton(
                ActiveSet {
                    rows,
                    lambda,
                    norms,
                    eta,
                    apex,
                    mu,
                    v: conic.y.clone(),
                },
                POLISH_CHANGES,
            )
        }
    }
}
