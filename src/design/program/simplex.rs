//! The LP warm start: a vertex basis from clarabel's duals and simplex pivots on it.

use super::{ActiveSet, Reduced, TOL, kkt::unique_optimum};
use nalgebra::{DMatrix, DVector};

impl Reduced {
    /// A vertex basis of an LP from clarabel's point y and duals z: the rows its multipliers
    /// support (largest first), then the rest by slack, n linearly independent rows.
    pub(super) fn basis_from_duals(&self, y: &DVector<f64>, z: &[f64]) -> Vec<usize> {
        let zmax = crate::numeric::max_abs(z.iter());
        let mut order: Vec<usize> = (0..self.rows.len()).collect();
        let key = |i: usize| {
            (
                self.is_zero(i),
                z[i] > TOL.dual_support * zmax,
                z[i],
                self.rel_slack(i, y),
            )
        };
        order.sort_by(|&a, &b| {
            let (ka, kb) = (key(a), key(b));
            kb.0.cmp(&ka.0)
                .then(kb.1.cmp(&ka.1))
                .then(if ka.1 && kb.1 {
                    kb.2.total_cmp(&ka.2)
                } else {
                    ka.3.total_cmp(&kb.3)
                })
                .then(a.cmp(&b))
        });
        independent_rows(&self.rows, &order, self.n)
    }

    /// Simplex steps on an LP (P = 0, linear rows only) from a basis of n rows held with
    /// equality: y = B⁻¹ b_B, multipliers λ = −B⁻ᵀ q. A violated row enters by a dual simplex
    /// step (the leaving row keeps λ ≥ 0: a cut added to an optimal basis); a negative
    /// multiplier leaves by a primal simplex step (ratio test on the slacks). At most `steps`
    /// pivots; the basis is returned only once primal feasible (every row to `feasibility` of
    /// its scale), dual feasible (λ ≥ −`dual_feasibility` on inequality rows) and solved to
    /// `basis_residual`: then y is an exact optimum. None on anything else.
    pub(super) fn lp_basis(&self, mut basis: Vec<usize>, steps: usize) -> Option<ActiveSet> {
        let n = self.n;
        let (rows, rhs) = (&self.rows, &self.rhs);
        if basis.len() != n {
            return None;
        }
        for _ in 0..=steps {
            let b = DMatrix::from_fn(n, n, |r, c| rows[basis[r]][c]);
            let lu = b.clone().lu();
            let lut = b.transpose().lu();
            let bb = DVector::from_iterator(n, basis.iter().map(|&i| rhs[i]));
            let y = lu.solve(&bb)?;
            let lambda = lut.solve(&(-&self.q))?;
            if y.iter().chain(lambda.iter()).any(|v| !v.is_finite()) {
                return None;
            }
            let err = (&b * &y - &bb)
                .amax()
                .max((b.transpose() * &lambda + &self.q).amax());
            let scale = 1.0 + bb.amax() + self.q.amax() + b.amax() * (y.amax() + lambda.amax());
            if err > TOL.basis_residual * scale {
                return None;
            }
            let entering = (0..rows.len())
                .filter(|i| !basis.contains(i))
                .map(|i| (i, self.rel_slack(i, &y)))
                .filter(|&(_, sl)| sl < -TOL.feasibility)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            let negative = (0..n)
                .filter(|&w| !self.is_zero(basis[w]))
                .map(|w| (w, lambda[w]))
                .filter(|&(_, l)| l < -TOL.dual_feasibility)
                .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)));
            match (entering, negative) {
                (None, None) => {
                    let strong: Vec<DVector<f64>> = (0..n)
                        .filter(|&w| {
                            self.is_zero(basis[w]) || lambda[w] > TOL.strong_multiplier * scale
                        })
                        .map(|w| DVector::from_column_slice(&rows[basis[w]]))
                        .collect();
                    if !unique_optimum(&DMatrix::zeros(n, n), &strong) {
                        return None;
                    }
                    return Some(ActiveSet {
                        rows: basis,
                        lambda: lambda.as_slice().to_vec(),
                        norms: Vec::new(),
                        eta: Vec::new(),
                        apex: Vec::new(),
                        mu: Vec::new(),
                        v: y,
                    });
                }
                (Some((i, _)), None) => {
                    // Dual simplex: a_i = Bᵀu; λ − θu stays ≥ 0 up to the first ratio.
                    let u = lut.solve(&DVector::from_column_slice(&rows[i]))?;
                    let leave = (0..n)
                        .filter(|&w| !self.is_zero(basis[w]) && u[w] > TOL.pivot)
                        .map(|w| (w, lambda[w].max(0.0) / u[w]))
                        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
                    basis[leave.0] = i;
                }
                (None, Some((w, _))) => {
                    // Primal simplex: row w leaves its bound along B d = −e_w.
                    let mut e = DVector::zeros(n);
                    e[w] = -1.0;
                    let d = lu.solve(&e)?;
                    let enter = (0..rows.len())
                        .filter(|i| !basis.contains(i))
                        .filter_map(|i| {
                            let ad: f64 = rows[i].iter().zip(d.iter()).map(|(a, x)| a * x).sum();
                            (ad > TOL.pivot * self.scales[i])
                                .then(|| (i, Self::slack(&rows[i], rhs[i], &y).max(0.0) / ad))
                        })
                        .min_by(|a, b| a.1.total_cmp(&b.1).then(a.0.cmp(&b.0)))?;
                    basis[w] = enter.0;
                }
                (Some(_), Some(_)) => return None, // neither primal nor dual feasible
            }
        }
        None
    }
}

/// The rows of `order` (in that order) that are linearly independent of those kept before
/// them (modified Gram–Schmidt, relative tolerance `independence`), at most n.
fn independent_rows(rows: &[Vec<f64>], order: &[usize], n: usize) -> Vec<usize> {
    let mut basis: Vec<DVector<f64>> = Vec::new();
    let mut kept = Vec::new();
    for &i in order {
        if kept.len() == n {
            break;
        }
        let mut v = DVector::from_column_slice(&rows[i]);
        let norm = v.norm();
        for b in &basis {
            let d = b.dot(&v);
            v.axpy(-d, b, 1.0);
        }
        let rest = v.norm();
        if rest > TOL.independence * norm {
            basis.push(v / rest);
            kept.push(i);
        }
    }
    kept
}
