//! KKT algebra shared by the active-set steps: the KKT matrix and the uniqueness test.

use super::TOL;
use nalgebra::{DMatrix, DVector};

/// Whether an optimum with Hessian H and strongly active constraint gradients `strong`
/// (multiplier above `strong_multiplier` of the scale, or equalities) is unique: H positive definite on the
/// null space of those gradients (the second-order sufficient condition with strict
/// complementarity). A flat optimal face (singular P, or an LP vertex with zero
/// multipliers) fails it; an active-set method would stop at an arbitrary point of the face,
/// and exchange points would chase peaks that move from round to round, so clarabel's
/// central point is kept instead.
pub(super) fn unique_optimum(h: &DMatrix<f64>, strong: &[DVector<f64>]) -> bool {
    let n = h.nrows();
    // Null space of the gradients from the eigenvectors of GᵀG with tiny eigenvalues
    // (eigenvalues below `null_space` of the largest: singular values below 1e-7).
    let mut gtg = DMatrix::<f64>::zeros(n, n);
    for g in strong {
        gtg += g * g.transpose();
    }
    let eig = gtg.symmetric_eigen();
    let top = eig.eigenvalues.amax();
    let null: Vec<usize> = (0..n)
        .filter(|&i| eig.eigenvalues[i] <= TOL.null_space * top.max(f64::MIN_POSITIVE))
        .collect();
    if null.is_empty() {
        return true;
    }
    let basis = DMatrix::from_fn(n, null.len(), |r, c| eig.eigenvectors[(r, null[c])]);
    let reduced = basis.transpose() * h * &basis;
    let reduced = (&reduced + reduced.transpose()) * 0.5;
    let min = reduced.symmetric_eigen().eigenvalues.min();
    min > TOL.positive_curvature * (1.0 + h.amax())
}

/// The KKT matrix [H Jᵀ; J 0].
pub(super) fn kkt_matrix(h: &DMatrix<f64>, jac: &DMatrix<f64>) -> DMatrix<f64> {
    let (kc, n) = jac.shape();
    let mut kkt = DMatrix::zeros(n + kc, n + kc);
    kkt.view_mut((0, 0), (n, n)).copy_from(h);
    kkt.view_mut((n, 0), (kc, n)).copy_from(jac);
    kkt.view_mut((0, n), (n, kc)).copy_from(&jac.transpose());
    kkt
}

/// [a; b].
pub(super) fn stack2(a: &DVector<f64>, b: &DVector<f64>) -> DVector<f64> {
    DVector::from_iterator(a.len() + b.len(), a.iter().chain(b.iter()).copied())
}
